"""A Python client for the nullspace planning server.

`Client` wraps the REST operations a ground station uses (sessions: create, step, control, history;
inputs: obstacles, target, planner, joints) and the WebSocket stream of Frames (`Client.stream`,
async). `frames_to_dataframe` and `read_jsonl` turn Frames into a pandas DataFrame with the columns
of `trace.csv`. The typed models are generated from `api/openapi.json` by openapi-python-client
(`nullspace.generated`; `clients/python/generate.sh` regenerates them). docs/python.md has more.
"""

from .client import ApiError, Client
from .dataframe import frame_row, frames_to_dataframe, read_jsonl
from .generated.models import Frame, Scenario, Session

__all__ = [
    "ApiError",
    "Client",
    "Frame",
    "Scenario",
    "Session",
    "frame_row",
    "frames_to_dataframe",
    "read_jsonl",
]
