import sys

from genhrl_dsl.cli import main

sys.exit(main())
