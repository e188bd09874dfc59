import sys

from symdesign.cli import main

sys.exit(main())
