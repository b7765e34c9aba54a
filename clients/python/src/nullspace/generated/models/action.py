from enum import StrEnum


class Action(StrEnum):
    PAUSE = "pause"
    PLAY = "play"
    RESET = "reset"

    def __str__(self) -> str:
        return str(self.value)
