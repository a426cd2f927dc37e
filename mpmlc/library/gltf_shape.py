"""Shape checks on a glTF's JSON before the footage reader walks it (issue 18): the
lists it walks hold objects, and the nodes form a tree. Each returns what is wrong, in
words, or None; `gltf_footage` turns that into LP002."""

from __future__ import annotations

from typing import Any

_OBJECT_LISTS = ("accessors", "animations", "bufferViews", "buffers", "images", "materials",
                 "meshes", "nodes", "samplers", "scenes", "skins", "textures", "cameras")


def shape_problem(raw: dict[str, Any]) -> str | None:
    """The lists the reader walks hold objects: a `null` among the nodes or buffers (which
    pygltflib passes on as None) is a broken file, not an attribute error later."""
    for key in _OBJECT_LISTS:
        items = raw.get(key, [])
        if not isinstance(items, list) or not all(isinstance(i, dict) for i in items):
            return f"'{key}' is not a list of objects"
    for i, animation in enumerate(raw.get("animations", [])):
        for key in ("channels", "samplers"):
            items = animation.get(key, [])
            if not isinstance(items, list) or not all(isinstance(c, dict) for c in items):
                return f"animation {i}: '{key}' is not a list of objects"
        if not all(isinstance(c.get("target", {}), dict) for c in animation.get("channels", [])):
            return f"animation {i}: a channel's 'target' is not an object"
    return None


def cycle_problem(parents: dict[int, int]) -> str | None:
    """One parent per node is not yet a tree: nodes that are each other's child (a
    cycle) would make every walk up to the root endless. Each node is walked once."""
    done: set[int] = set()  # nodes whose ancestors end at a root
    for start in parents:
        walk: list[int] = []
        seen: set[int] = set()
        node: int | None = start
        while node is not None and node not in done:
            if node in seen:
                return (f"nodes {sorted(seen)[:8]} are each other's ancestors (a cycle: "
                        "the nodes are not a tree)")
            seen.add(node)
            walk.append(node)
            node = parents.get(node)
        done.update(walk)
    return None
