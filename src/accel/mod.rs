//! Bounding volume hierarchy (binned SAH build, conservative traversal).
