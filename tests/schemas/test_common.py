"""Shared schema helpers: field paths in error messages."""


def test_a_top_level_field_named_like_a_union_tag_keeps_its_name():
    # "wheelchair" tags a room's object; a participant file's top-level field has the name
    # too (the room schema, imported first, registers the tag)
    import taskcentric.schemas.room  # noqa: F401
    from taskcentric.schemas.common import UNION_TAGS, field_path

    assert "wheelchair" in UNION_TAGS
    assert field_path(("wheelchair", "seat_height")) == "wheelchair.seat_height"
    assert field_path(("objects", 0, "wheelchair", "seat_height")) == "objects[0].seat_height"
