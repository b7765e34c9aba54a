from enum import StrEnum


class RunState(StrEnum):
    FINISHED = "finished"
    PAUSED = "paused"
    PLAYING = "playing"

    def __str__(self) -> str:
        return str(self.value)
