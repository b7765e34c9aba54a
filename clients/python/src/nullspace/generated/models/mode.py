from enum import StrEnum


class Mode(StrEnum):
    LOCKSTEP = "lockstep"
    REALTIME = "realtime"

    def __str__(self) -> str:
        return str(self.value)
