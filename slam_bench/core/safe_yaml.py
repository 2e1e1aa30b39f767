"""YAML for files a user hands us (benchmark configs, map YAMLs): yaml.safe_load with bounds.

safe_load shares the object an alias points to, so a "billion laughs" file is small in memory
until something walks it: hashing or printing the config then expands it without bound
(37 s and 2 GB before a MemoryError, measured). The composed node graph is checked first: its
EXPANDED size (what a walk would visit) is counted with memoisation, in time linear in the
file, and anything above `max_nodes`, or an alias that refers to itself, is refused in one line.

Everything we load is also written back as JSON (results.json, metrics.json, the service's job
files) or handed to ROS, so the loader refuses what JSON cannot hold (a date, `!!binary`,
`!!set`) at the line it is on, instead of a "not JSON serialisable" traceback after the runs
are prepared. safe_load also keeps the last of two equal keys in a mapping without a word; a
duplicate key is refused here too, since which value the user meant cannot be known.
"""

from __future__ import annotations

from typing import Any

import yaml

from slam_bench.errors import SlamBenchError

# A benchmark config or map YAML has tens to hundreds of nodes; 100,000 leaves room for a
# generated one while a walk over it stays well under a second.
MAX_EXPANDED_NODES = 100_000


class _TooBig(Exception):
    pass


# Tags SafeLoader turns into Python objects that have no JSON form.
_NO_JSON_FORM = {
    "tag:yaml.org,2002:timestamp": "a date or time has no JSON form (quote it for a string)",
    "tag:yaml.org,2002:binary": "a !!binary value has no JSON form",
    "tag:yaml.org,2002:set": "a !!set has no JSON form (use a list)",
}
_MERGE_TAG = "tag:yaml.org,2002:merge"


class _StrictLoader(yaml.SafeLoader):
    """SafeLoader refusing duplicate keys and values without a JSON form."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        # Before SafeConstructor flattens `<<` merges: a key given explicitly may override a
        # merged one (that is what a merge is for), but not another explicit key.
        seen: set[Any] = set()
        for key_node, _ in node.value:
            if key_node.tag == _MERGE_TAG:
                continue
            key = self.construct_object(key_node, deep=True)
            try:
                duplicate = key in seen
                seen.add(key)
            except TypeError:
                continue  # unhashable: SafeConstructor names it below
            if duplicate:
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate key {key!r} in a mapping", key_node.start_mark
                )
        return super().construct_mapping(node, deep=deep)


def _refuse_no_json_form(loader: yaml.SafeLoader, node: yaml.Node) -> Any:
    raise yaml.constructor.ConstructorError(None, None, _NO_JSON_FORM[node.tag], node.start_mark)


for _tag in _NO_JSON_FORM:
    _StrictLoader.add_constructor(_tag, _refuse_no_json_form)


def _expanded_size(root: yaml.Node, limit: int) -> int:
    """Nodes a full walk visits (an aliased node counts every time it is reached)."""
    sizes: dict[int, int] = {}
    on_path: set[int] = set()

    def size(node: yaml.Node) -> int:
        key = id(node)
        if key in sizes:
            return sizes[key]
        if key in on_path:
            raise _TooBig("an alias refers to a node that contains it (a recursive structure)")
        total = 1
        if isinstance(node, (yaml.SequenceNode, yaml.MappingNode)):
            on_path.add(key)
            children = (
                node.value
                if isinstance(node, yaml.SequenceNode)
                else [n for pair in node.value for n in pair]
            )
            for child in children:
                total += size(child)
                if total > limit:
                    raise _TooBig(f"it expands to more than {limit:,} nodes (aliases)")
            on_path.discard(key)
        sizes[key] = total
        return total

    return size(root)


def load_yaml(
    text: str, label: str, error: type[SlamBenchError], max_nodes: int = MAX_EXPANDED_NODES
) -> Any:
    """The document in `text`, or `error` naming `label` and the problem, in one line."""
    try:
        loader = _StrictLoader(text)  # refuses unprintable characters already
    except yaml.YAMLError as exc:
        raise error(f"{label}: invalid YAML: {' '.join(str(exc).split())}") from None
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        _expanded_size(node, max_nodes)
        return loader.construct_document(node)
    except _TooBig as exc:
        raise error(f"{label}: YAML refused: {exc}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or " ".join(str(exc).split())
        raise error(f"{label}: invalid YAML{where}: {problem}") from None
    except RecursionError:
        raise error(f"{label}: YAML nested too deeply") from None
    finally:
        loader.dispose()
