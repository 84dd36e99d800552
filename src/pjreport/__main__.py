"""``python -m pjreport`` = the ``pjreport`` command."""
from pjreport.cli import main

if __name__ == "__main__":
    main()
