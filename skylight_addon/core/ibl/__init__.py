"""Image-based lighting: fisheye HDR pictures to world textures and concentrated sources."""
