"""Physics, images and algorithms in pure Python and numpy. Nothing here imports bpy."""
