"""``tags.json``: the reader lives in :mod:`vass_base.tag_file` (the renderer reads it too)."""

from vass_base.tag_file import (
    FAMILIES,
    MAX_TAG_SIZE_M,
    MIN_TAG_SIZE_M,
    Tag,
    TagSet,
    read_tag_file,
    tag_set_from_dict,
    tag_set_to_dict,
)

__all__ = ["FAMILIES", "MAX_TAG_SIZE_M", "MIN_TAG_SIZE_M", "Tag", "TagSet", "read_tag_file",
           "tag_set_from_dict", "tag_set_to_dict"]
