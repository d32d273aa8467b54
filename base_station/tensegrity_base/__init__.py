"""Base station of the 3-bar tensegrity robot. Never imports torch."""
