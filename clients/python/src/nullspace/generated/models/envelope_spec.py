from enum import StrEnum


class EnvelopeSpec(StrEnum):
    ENCLOSING = "enclosing"
    PAPER = "paper"

    def __str__(self) -> str:
        return str(self.value)
