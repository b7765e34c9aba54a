from enum import StrEnum


class PredictionSpec(StrEnum):
    EXACT = "exact"
    PAPER = "paper"

    def __str__(self) -> str:
        return str(self.value)
