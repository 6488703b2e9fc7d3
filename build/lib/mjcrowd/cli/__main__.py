import sys

from mjcrowd.cli.app import main

sys.exit(main())
