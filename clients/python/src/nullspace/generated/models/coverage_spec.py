from enum import StrEnum


class CoverageSpec(StrEnum):
    CONTINUOUS = "continuous"
    SAMPLES = "samples"

    def __str__(self) -> str:
        return str(self.value)
