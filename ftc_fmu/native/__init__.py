"""Native C FMU support: the portable C runtime (``runtime/``) that generated C FMUs compile in."""
