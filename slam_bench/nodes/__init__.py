"""ROS 2 nodes: player, recorder, evaluator, monitor and the SLAM wrappers. Only here rclpy."""

import sys

# Every message type's type support is imported through rosidl_generator_py, whose package
# __init__ also imports its code generator (rosidl_parser, lark) and goes on without it on
# ImportError. No node generates code, and that import cost each node process ~0.05 s of CPU
# (0.45 against 0.40 s for rclpy.init and one publisher, best of 10, on the 2-core test
# machine): a None entry makes it an ImportError.
sys.modules.setdefault("rosidl_generator_py.generate_py_impl", None)  # type: ignore[arg-type]
