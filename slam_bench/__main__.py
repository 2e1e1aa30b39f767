import sys

from slam_bench.cli.main import main

sys.exit(main())
