"""The Gymnasium environments and their registration."""
