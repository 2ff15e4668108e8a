"""Task scenes (hooking, sweeping, hammering): objects, reset, metric, tooltip waypoints."""
