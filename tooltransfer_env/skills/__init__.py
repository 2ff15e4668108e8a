"""Task models learned from demonstrations."""
