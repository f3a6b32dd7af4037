"""One function a figure. Every function takes data objects and a path, and writes a
PNG atomically."""
