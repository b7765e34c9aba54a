from enum import StrEnum


class StepStopped(StrEnum):
    CANCELLED = "cancelled"
    DELETED = "deleted"
    PAUSED = "paused"
    RESET = "reset"
    SHUTDOWN = "shutdown"

    def __str__(self) -> str:
        return str(self.value)
