"""`slam-bench serve`: the testing service the paper describes, on the orchestrator that exists.

People choose sequences and algorithms in a browser (or through the JSON API), the server runs
each job as an `orchestrate` child process, pushes the live metrics to the page and serves the
finished report. Nothing here imports ROS: live metrics come from a `slam-bench monitor` child.
"""
