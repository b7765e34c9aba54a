from enum import StrEnum


class SamplingPaper(StrEnum):
    PAPER = "paper"

    def __str__(self) -> str:
        return str(self.value)
