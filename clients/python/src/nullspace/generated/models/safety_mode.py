from enum import StrEnum


class SafetyMode(StrEnum):
    PREDICTIVE = "predictive"
    SUPERVISOR = "supervisor"

    def __str__(self) -> str:
        return str(self.value)
