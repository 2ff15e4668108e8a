"""Tools the arm holds: the Tool type, the registry, meshes, tooltips and ground truth."""
