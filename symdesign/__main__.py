import sys

from symdesign.cli.app import main

sys.exit(main())
