"""The hand-written layer over the generated models: one `Client` for the REST operations a ground
station uses, and the WebSocket stream of Frames.

Bodies may be given as the generated models or as plain dicts of the JSON that docs/api.md shows
(`{"pose": {"position": [x, y, z]}}`); answers are always the generated models
(`nullspace.generated.models`), so an answer the schema does not promise fails to parse here
rather than later in the caller's code. Every refusal raises `ApiError` with the server's
`{code, message, field}`; transport failures are httpx's and websockets' own exceptions.
"""

from __future__ import annotations

import json
from collections.abc import AsyncIterator, Callable, Mapping, Sequence
from contextlib import AbstractAsyncContextManager, asynccontextmanager
from typing import Any, Generic, TypeVar, overload

import httpx

from .generated import AuthenticatedClient
from .generated import Client as PlainClient
from .generated.api.examples import get_example, list_examples
from .generated.api.obstacles import delete_obstacle, patch_obstacle, put_obstacle
from .generated.api.sessions import (
    control_session,
    create_session,
    delete_session,
    get_session,
    list_sessions,
    patch_planner,
    put_joints,
    put_target,
    session_history,
    step_session,
)
from .generated.api.simulate import simulate
from .generated.models import (
    Action,
    ControlRequest,
    CreateSession,
    ErrorBody,
    ExampleInfo,
    ExampleList,
    Frame,
    JointsRequest,
    Mode,
    ObstacleBody,
    ObstaclePatch,
    ObstacleResponse,
    ObstacleSpec,
    PlannerPatch,
    PoseSpec,
    Scenario,
    Session,
    SessionHistory,
    SessionList,
    SessionSummary,
    SimulateResponse,
    StepRequest,
    StepResponse,
    TargetSpec,
    TwistSpec,
)
from .generated.types import UNSET

M = TypeVar("M")

#: Largest WebSocket message accepted, bytes: a `hello` carries the whole scenario (up to 1000
#: obstacles), far more than a Frame.
MAX_MESSAGE_BYTES = 64 * 1024 * 1024


class ApiError(Exception):
    """The server refused a request: HTTP `status` (0 for a WebSocket `error` message) and the
    body's `code`, `message` and `field` (the JSON path of the offending value, or None)."""

    def __init__(self, status: int, code: str, message: str, field: str | None = None):
        super().__init__(f"{status} {code}: {message}" + (f" (field {field})" if field else ""))
        self.status = status
        self.code = code
        self.message = message
        self.field = field


def _model(cls: type[M], value: M | Mapping[str, Any]) -> M:
    """`value` as the model `cls`: a model is kept, a dict is parsed."""
    if isinstance(value, cls):
        return value
    if isinstance(value, Mapping):
        return cls.from_dict(dict(value))  # type: ignore[attr-defined]
    raise TypeError(f"expected a {cls.__name__} or a dict, got {type(value).__name__}")


def _error(status: int, content: bytes) -> ApiError:
    """The ApiError of a refused request, from its body when it is the documented one."""
    try:
        body = ErrorBody.from_dict(json.loads(content))
        field = body.error.field if isinstance(body.error.field, str) else None
        return ApiError(status, body.error.code, body.error.message, field)
    except (ValueError, KeyError, TypeError, AttributeError):
        text = content[:200].decode("utf-8", "replace")
        return ApiError(status, "unexpected", text or "no body")


class Client:
    """A nullspace server at `base_url` (e.g. `http://127.0.0.1:8080`), with its bearer `token`
    if it was started with one. `timeout` is per request, s.

    `api` is the generated client, for the operations not wrapped here: pass it as `client=` to
    any module of `nullspace.generated.api`.
    """

    def __init__(self, base_url: str = "http://127.0.0.1:8080", token: str | None = None, timeout: float = 30.0):
        self.base_url = base_url.rstrip("/")
        self.token = token
        per_request = httpx.Timeout(timeout)
        if token is None:
            self.api: PlainClient | AuthenticatedClient = PlainClient(base_url=self.base_url, timeout=per_request)
        else:
            self.api = AuthenticatedClient(base_url=self.base_url, token=token, timeout=per_request)

    def _call(self, operation: Any, expected: type[M] | None, **kwargs: Any) -> M | None:
        """Calls a generated operation; answers its parsed body (an `expected`), or None for an
        answer without one; raises ApiError for any other status."""
        response = operation.sync_detailed(client=self.api, **kwargs)
        status = int(response.status_code)
        if not 200 <= status < 300:
            raise _error(status, response.content)
        if expected is None:
            return None
        if not isinstance(response.parsed, expected):
            raise ApiError(status, "unexpected", f"the answer is not a {expected.__name__}")
        return response.parsed

    # Examples and whole runs.

    def examples(self) -> list[ExampleInfo]:
        """The example scenarios built into the server (name, title, description, group)."""
        listed = self._call(list_examples, ExampleList)
        return list(listed.examples)

    def example(self, name: str) -> dict[str, Any]:
        """The example scenario `name`, as the JSON dict a scenario file holds (edit it, then
        pass it to `create_session`)."""
        return self._call(get_example, Scenario, name=name).to_dict()

    def simulate(self, scenario: Scenario | Mapping[str, Any]) -> SimulateResponse:
        """Runs a scenario to its end (at most 100000 ticks): its summary and every Frame."""
        return self._call(simulate, SimulateResponse, body=_model(Scenario, scenario))

    # Sessions.

    def create_session(
        self,
        scenario: Scenario | Mapping[str, Any],
        *,
        mode: Mode | str = Mode.LOCKSTEP,
        speed: float | None = None,
        paused: bool | None = None,
    ) -> Session:
        """A new session of `scenario`: `lockstep` (it moves only when stepped; the default
        here) or `realtime` (it plays at `speed` × real time unless `paused`)."""
        body = CreateSession(
            scenario=_model(Scenario, scenario),
            mode=Mode(mode),
            speed=UNSET if speed is None else speed,
            paused=UNSET if paused is None else paused,
        )
        return self._call(create_session, Session, body=body)

    def session(self, session_id: str) -> Session:
        """A session: its state, current configuration and last Frame."""
        return self._call(get_session, Session, id=str(session_id))

    def sessions(self) -> list[SessionSummary]:
        """Every session on the server."""
        return list(self._call(list_sessions, SessionList).sessions)

    def delete_session(self, session_id: str) -> None:
        """Deletes a session (its subscribers get `session_deleted`, then the socket closes)."""
        self._call(delete_session, None, id=str(session_id))

    def step(self, session_id: str, steps: int = 1) -> Frame:
        """Advances a lockstep (or paused realtime) session by `steps` ticks; its last Frame."""
        answer = self._call(step_session, StepResponse, id=str(session_id), body=StepRequest(steps=steps))
        return answer.frame

    def control(self, session_id: str, action: Action | str, speed: float | None = None) -> Session:
        """`play`, `pause` or `reset` a realtime session (reset also a lockstep one)."""
        body = ControlRequest(action=Action(action), speed=UNSET if speed is None else speed)
        return self._call(control_session, Session, id=str(session_id), body=body)

    def history(self, session_id: str) -> list[Frame]:
        """The Frames the server kept of the session's run (the whole run, evenly thinned)."""
        return list(self._call(session_history, SessionHistory, id=str(session_id)).frames)

    # Inputs.

    def put_obstacle(
        self, session_id: str, obstacle_id: str, obstacle: ObstacleBody | Mapping[str, Any]
    ) -> ObstacleSpec:
        """Adds or replaces an obstacle (primitives, pose, motion, margin, weight)."""
        answer = self._call(
            put_obstacle, ObstacleResponse, id=str(session_id), oid=obstacle_id, body=_model(ObstacleBody, obstacle)
        )
        return answer.obstacle

    def patch_obstacle(
        self,
        session_id: str,
        obstacle_id: str,
        *,
        pose: PoseSpec | Mapping[str, Any] | None = None,
        twist: TwistSpec | Mapping[str, Any] | None = None,
        t: float | None = None,
    ) -> ObstacleSpec:
        """A tracked obstacle's new pose and/or twist, as measured at session time `t` (default:
        now). A pose without a twist makes the server estimate the twist from the previous pose."""
        body = ObstaclePatch(
            pose=UNSET if pose is None else _model(PoseSpec, pose),
            twist=UNSET if twist is None else _model(TwistSpec, twist),
            t=UNSET if t is None else t,
        )
        answer = self._call(patch_obstacle, ObstacleResponse, id=str(session_id), oid=obstacle_id, body=body)
        return answer.obstacle

    def delete_obstacle(self, session_id: str, obstacle_id: str) -> None:
        """Removes an obstacle."""
        self._call(delete_obstacle, None, id=str(session_id), oid=obstacle_id)

    def patch_planner(
        self, session_id: str, patch: PlannerPatch | Mapping[str, Any] | None = None, **fields: Any
    ) -> Session:
        """Changes planner settings from the next tick: `k_max`, `lambda` (or `lambda_=`),
        `sampling`, `envelope`, `avoidance`, given as a dict or as keywords."""
        if patch is None:
            patch = {("lambda" if k == "lambda_" else k): v for k, v in fields.items()}
        elif fields:
            raise TypeError("give the planner patch as a dict or as keywords, not both")
        return self._call(patch_planner, Session, id=str(session_id), body=_model(PlannerPatch, patch))

    def put_target(self, session_id: str, target: TargetSpec | Mapping[str, Any]) -> Session:
        """A new end-effector target: pose and/or motion."""
        return self._call(put_target, Session, id=str(session_id), body=_model(TargetSpec, target))

    def put_joints(self, session_id: str, q: Sequence[float]) -> None:
        """The measured joint angles, rad: the plan continues from them at the next tick."""
        response = put_joints.sync_detailed(client=self.api, id=str(session_id), body=JointsRequest(q=list(q)))
        if not 200 <= int(response.status_code) < 300:
            raise _error(int(response.status_code), response.content)

    # The WebSocket.

    def stream_url(self, session_id: str) -> str:
        """The session's WebSocket address."""
        if self.base_url.startswith("https://"):
            root = "wss://" + self.base_url[len("https://") :]
        elif self.base_url.startswith("http://"):
            root = "ws://" + self.base_url[len("http://") :]
        else:
            root = self.base_url
        return f"{root}/api/v1/sessions/{session_id}/stream"

    @overload
    def subscribe(
        self, session_id: str, every: int = 1, fields: None = None
    ) -> AbstractAsyncContextManager[Stream[Frame]]: ...
    @overload
    def subscribe(
        self, session_id: str, every: int = 1, *, fields: Sequence[str]
    ) -> AbstractAsyncContextManager[Stream[dict[str, Any]]]: ...
    def subscribe(
        self, session_id: str, every: int = 1, fields: Sequence[str] | None = None
    ) -> AbstractAsyncContextManager[Stream[Any]]:
        """Opens the session's WebSocket and waits for its `hello`: every Frame published from
        then on reaches the `Stream` (every `every`-th; the newest one when the consumer is
        slower than the session). Closed when the block ends.

            async with client.subscribe(sid) as frames:
                await asyncio.to_thread(client.step, sid, 10)
                async for frame in frames: ...

        `fields` (e.g. `["q", "qdot", "d_min"]`): a compact stream of only these Frame members
        (and `t`), each Frame a dict of them rather than a generated `Frame`; an unknown name is
        refused (`ApiError`, field `fields[i]`) when the iteration reads the answer.
        """
        return self._subscribe(session_id, every, None if fields is None else list(fields))

    @asynccontextmanager
    async def _subscribe(self, session_id: str, every: int, fields: list[str] | None) -> AsyncIterator[Stream[Any]]:
        from websockets.asyncio.client import connect

        headers = {} if self.token is None else {"Authorization": f"Bearer {self.token}"}
        async with connect(
            self.stream_url(session_id), additional_headers=headers, max_size=MAX_MESSAGE_BYTES
        ) as socket:
            stream: Stream[Any] = Stream(socket, Frame.from_dict if fields is None else dict)
            hello = await stream._message()
            if hello is None or hello.get("type") != "hello":
                raise ApiError(0, "unexpected", f"the stream did not open with a hello: {hello}")
            stream.session = Session.from_dict(hello["session"])
            if every != 1 or fields is not None:
                message: dict[str, Any] = {"type": "subscribe", "every": every}
                if fields is not None:
                    message["fields"] = fields
                await stream.send(message)
            yield stream

    @overload
    def stream(
        self, session_id: str, every: int = 1, limit: int | None = None, fields: None = None
    ) -> AsyncIterator[Frame]: ...
    @overload
    def stream(
        self, session_id: str, every: int = 1, limit: int | None = None, *, fields: Sequence[str]
    ) -> AsyncIterator[dict[str, Any]]: ...
    async def stream(
        self, session_id: str, every: int = 1, limit: int | None = None, fields: Sequence[str] | None = None
    ) -> AsyncIterator[Any]:
        """The session's Frames as they are published from the moment the socket opens (every
        `every`-th; at most `limit` of them; with `fields`, dicts of those members, as
        `subscribe`); ends when the server closes the socket. For a lockstep session stepped by
        the same program, `subscribe` tells when the socket is open."""
        if limit is not None and limit <= 0:
            return
        count = 0
        async with self._subscribe(session_id, every, None if fields is None else list(fields)) as frames:
            async for frame in frames:
                yield frame
                count += 1
                if limit is not None and count >= limit:
                    return


F = TypeVar("F")


class Stream(Generic[F]):
    """An open session stream (`Client.subscribe`): iterate it for Frames (generated `Frame`s,
    or dicts of the members subscribed with `fields`). `session` is the
    hello's Session; `events` collects the `event` messages met so far (dicts: `event`, `t`,
    `detail`), `missed` the Frames skipped for this subscriber and `missed_events` the events
    it was too slow for (docs/api.md). `replan` says whether the Frame last returned is a
    re-plan: a realtime session's answer to an update before its next tick, which sends the
    same `step` again when due (docs/server.md, "Updates are answered at once")."""

    def __init__(self, socket: Any, parse: Callable[[dict[str, Any]], F]):
        self._socket = socket
        self._parse = parse
        self.session: Session | None = None
        self.events: list[dict[str, Any]] = []
        self.missed = 0
        self.missed_events = 0
        self.replan = False

    async def _message(self) -> dict[str, Any] | None:
        """The next message, or None once the server closed the socket normally."""
        from websockets.exceptions import ConnectionClosedOK

        try:
            return json.loads(await self._socket.recv())
        except ConnectionClosedOK:
            return None

    async def send(self, message: Mapping[str, Any]) -> None:
        """Sends a client message (`{"type": "play"}`, `{"type": "obstacle_patch", …}`: docs/api.md);
        a refusal arrives as an `error` message, raised as ApiError by the iteration."""
        await self._socket.send(json.dumps(message))

    def __aiter__(self) -> Stream[F]:
        return self

    async def __anext__(self) -> F:
        """The next Frame; other messages are recorded on the way."""
        while True:
            message = await self._message()
            if message is None:
                raise StopAsyncIteration
            kind = message.get("type")
            if kind == "frame":
                self.missed += int(message.get("missed", 0))
                self.replan = bool(message.get("replan", False))
                return self._parse(message["frame"])
            if kind == "event":
                self.events.append(message)
            elif kind == "lagged":
                self.missed_events += int(message.get("missed_events", 0))
            elif kind == "error":
                detail = message.get("error") or {}
                raise ApiError(0, detail.get("code", "error"), detail.get("message", ""), detail.get("field"))
