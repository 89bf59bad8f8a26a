"""The run record on disk (SPEC.md §8, §9): writing it during a run and reading it back."""
