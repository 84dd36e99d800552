"""Example third-party pjreport plugin package."""
