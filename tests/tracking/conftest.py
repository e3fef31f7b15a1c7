"""The tracking tests' synthetic clips (tests/helpers/clips.py)."""

from helpers.clips import clip_factory, default_clip

__all__ = ["clip_factory", "default_clip"]
