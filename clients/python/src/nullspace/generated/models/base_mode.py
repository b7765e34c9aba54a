from enum import StrEnum


class BaseMode(StrEnum):
    FIXED = "fixed"
    FREE_FLOATING = "free_floating"

    def __str__(self) -> str:
        return str(self.value)
