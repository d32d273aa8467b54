"""Python codec of the tensegrity strut wire protocol (see protocol/SPEC.md)."""
