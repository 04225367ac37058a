"""Capture and Meter panels (devices issue): being written."""

classes = ()
