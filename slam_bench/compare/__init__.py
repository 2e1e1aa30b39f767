"""Compare two results folders and gate a change on it (`slam-bench compare`).

ROS-free, and apart from report/ on purpose: the report shows one results folder, from that
folder alone; a comparison reads two, takes a thresholds file and decides an exit code. It
reuses report/'s reader (loading.py), summaries (stats.py, aggregate.py), map rendering and
HTML helpers, so the numbers and the look are the report's, while report/ stays one job.

keys.py (what is compared and which way is better), significance.py (which test and why),
thresholds.py (the gate's file), comparison.py (matching and verdicts), then one writer per
output: markdown.py, junit.py, html_page.py (text.py their shared wording); outputs.py
writes them all.
"""
