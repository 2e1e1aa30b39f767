"""Check a JUnit XML document as CI systems read it: valid against test/fixtures/junit.xsd
(xmlschema), and every count attribute equal to what its elements hold."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import xmlschema

XSD = Path(__file__).resolve().parents[1] / "fixtures" / "junit.xsd"
OUTCOMES = {"failures": "failure", "errors": "error", "skipped": "skipped"}


def check_junit(text: str) -> ET.Element:
    """The parsed <testsuites>; AssertionError naming what is wrong."""
    schema = xmlschema.XMLSchema(XSD)
    errors = [str(e.reason) for e in schema.iter_errors(text)]
    assert not errors, errors
    root = ET.fromstring(text)
    assert root.tag == "testsuites"
    totals = dict.fromkeys(("tests", *OUTCOMES), 0)
    for suite in root.findall("testsuite"):
        cases = suite.findall("testcase")
        counts = {"tests": len(cases)}
        counts.update(
            {k: sum(c.find(tag) is not None for c in cases) for k, tag in OUTCOMES.items()}
        )
        for key, n in counts.items():
            assert int(suite.get(key, "-1")) == n, (suite.get("name"), key, n)
            totals[key] += n
    for key, n in totals.items():
        assert int(root.get(key, "-1")) == n, (key, n)
    return root
