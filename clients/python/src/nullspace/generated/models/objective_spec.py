from enum import StrEnum


class ObjectiveSpec(StrEnum):
    BARRIER = "barrier"
    PAPER = "paper"

    def __str__(self) -> str:
        return str(self.value)
