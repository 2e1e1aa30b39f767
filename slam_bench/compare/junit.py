"""The gate as JUnit XML, which every CI system shows as test results.

One <testsuite> per (sequence, algorithm), one <testcase> per gated metric of it
(classname `slam_bench.compare.<sequence>.<algorithm>`, name the metric's key); a crossed
threshold is a <failure>, a check without a baseline value is <skipped>. The counts (tests,
failures, errors, skipped) are on every suite and on <testsuites>, as the common JUnit schemas
require; time is 0 (the checks take no measurable time; the runs' times are in the reports).
Written with the standard library's ElementTree, which escapes every name and message.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from datetime import datetime, timezone

from slam_bench.compare.comparison import FAILED, SKIPPED, Comparison
from slam_bench.compare.text import difference, headline, side

__all__ = ["junit_xml"]


def junit_xml(comparison: Comparison) -> str:
    stamp = datetime.now(timezone.utc).replace(microsecond=0).isoformat()
    root = ET.Element("testsuites", name="slam-bench compare")
    totals = {"tests": 0, "failures": 0, "errors": 0, "skipped": 0}
    for cell in comparison.cells:
        gated = cell.gated
        if not gated:
            continue
        suite = ET.SubElement(root, "testsuite", name=cell.label, timestamp=stamp)
        counts = {"tests": len(gated), "failures": 0, "errors": 0, "skipped": 0}
        for row in gated:
            verdict = row.verdict
            assert verdict is not None  # gated rows have one
            case = ET.SubElement(
                suite,
                "testcase",
                name=row.key,
                classname=f"slam_bench.compare.{cell.sequence}.{cell.algorithm}",
                time="0",
            )
            detail = (
                f"baseline {side(row, 'baseline')}, candidate {side(row, 'candidate')}, "
                f"difference {difference(row)}, {row.significance.text()}"
            )
            if verdict.status == FAILED:
                counts["failures"] += 1
                failure = ET.SubElement(case, "failure", message=verdict.message, type="threshold")
                failure.text = detail
            elif verdict.status == SKIPPED:
                counts["skipped"] += 1
                ET.SubElement(case, "skipped", message=verdict.message)
            else:
                ET.SubElement(case, "system-out").text = f"{verdict.message}; {detail}"
        suite.attrib.update({k: str(v) for k, v in counts.items()}, time="0")
        for k, v in counts.items():
            totals[k] += v
    root.attrib.update({k: str(v) for k, v in totals.items()}, time="0")
    root.insert(0, ET.Comment(f" {headline(comparison)} "))
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"
