"""YAML for files a user hands us (benchmark configs, map YAMLs): yaml.safe_load with bounds.

safe_load shares the object an alias points to, so a "billion laughs" file is small in memory
until something walks it: hashing or printing the config then expands it without bound
(37 s and 2 GB before a MemoryError, measured). The composed node graph is checked first: its
EXPANDED size (what a walk would visit) is counted with memoisation, in time linear in the
file, and anything above `max_nodes`, or an alias that refers to itself, is refused in one line.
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
        loader = yaml.SafeLoader(text)  # refuses unprintable characters already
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
