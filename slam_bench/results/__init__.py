"""The results folder: its layout (layout.py) and crash-safe writing (atomic.py)."""
