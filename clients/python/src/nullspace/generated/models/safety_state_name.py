from enum import StrEnum


class SafetyStateName(StrEnum):
    AVOIDING = "avoiding"
    COLLISION = "collision"
    DECELERATING = "decelerating"
    HALTED = "halted"
    OK = "ok"

    def __str__(self) -> str:
        return str(self.value)
