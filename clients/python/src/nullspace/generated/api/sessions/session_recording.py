from http import HTTPStatus
from io import BytesIO
from typing import Any
from urllib.parse import quote

import httpx

from ... import errors
from ...client import AuthenticatedClient, Client
from ...models.error_body import ErrorBody
from ...types import File, Response


def _get_kwargs(
    id: str,
) -> dict[str, Any]:

    _kwargs: dict[str, Any] = {
        "method": "get",
        "url": "/api/v1/sessions/{id}/recording.mcap".format(
            id=quote(str(id), safe=""),
        ),
    }

    return _kwargs


def _parse_response(
    *, client: AuthenticatedClient | Client, response: httpx.Response
) -> ErrorBody | File | None:
    if response.status_code == 200:
        response_200 = File(payload=BytesIO(response.content))

        return response_200

    if response.status_code == 401:
        response_401 = ErrorBody.from_dict(response.json())

        return response_401

    if response.status_code == 404:
        response_404 = ErrorBody.from_dict(response.json())

        return response_404

    if response.status_code == 503:
        response_503 = ErrorBody.from_dict(response.json())

        return response_503

    if client.raise_on_unexpected_status:
        raise errors.UnexpectedStatus(response.status_code, response.content)
    else:
        return None


def _build_response(
    *, client: AuthenticatedClient | Client, response: httpx.Response
) -> Response[ErrorBody | File]:
    return Response(
        status_code=HTTPStatus(response.status_code),
        content=response.content,
        headers=response.headers,
        parsed=_parse_response(client=client, response=response),
    )


def sync_detailed(
    id: str,
    *,
    client: AuthenticatedClient,
) -> Response[ErrorBody | File]:
    """The session's kept frames as an MCAP recording.

     What it holds is in docs/recordings.md: joint states in ROS 2's
    `sensor_msgs/msg/JointState` (CDR), transforms and a 3-D scene as Foxglove `FrameTransforms`
    and `SceneUpdate` (JSON), d̂, clearance, gain and safety as JSON channels with their JSON
    Schemas; one message per kept frame on each. **Bounded**: it holds the frames the history
    keeps (`GET /sessions/{id}/history`): every frame while the run is short; once more than
    1024 were taken, at most 1024 evenly thinned from step 0 (spacing `stride`, a power of two),
    always ending with the current frame; none before the first tick (a valid recording with
    channels and no messages). The scene draws the obstacles as the session describes them now.

    Args:
        id (str):

    Raises:
        errors.UnexpectedStatus: If the server returns an undocumented status code and Client.raise_on_unexpected_status is True.
        httpx.TimeoutException: If the request takes longer than Client.timeout.

    Returns:
        Response[ErrorBody | File]
    """

    kwargs = _get_kwargs(
        id=id,
    )

    response = client.get_httpx_client().request(
        **kwargs,
    )

    return _build_response(client=client, response=response)


def sync(
    id: str,
    *,
    client: AuthenticatedClient,
) -> ErrorBody | File | None:
    """The session's kept frames as an MCAP recording.

     What it holds is in docs/recordings.md: joint states in ROS 2's
    `sensor_msgs/msg/JointState` (CDR), transforms and a 3-D scene as Foxglove `FrameTransforms`
    and `SceneUpdate` (JSON), d̂, clearance, gain and safety as JSON channels with their JSON
    Schemas; one message per kept frame on each. **Bounded**: it holds the frames the history
    keeps (`GET /sessions/{id}/history`): every frame while the run is short; once more than
    1024 were taken, at most 1024 evenly thinned from step 0 (spacing `stride`, a power of two),
    always ending with the current frame; none before the first tick (a valid recording with
    channels and no messages). The scene draws the obstacles as the session describes them now.

    Args:
        id (str):

    Raises:
        errors.UnexpectedStatus: If the server returns an undocumented status code and Client.raise_on_unexpected_status is True.
        httpx.TimeoutException: If the request takes longer than Client.timeout.

    Returns:
        ErrorBody | File
    """

    return sync_detailed(
        id=id,
        client=client,
    ).parsed


async def asyncio_detailed(
    id: str,
    *,
    client: AuthenticatedClient,
) -> Response[ErrorBody | File]:
    """The session's kept frames as an MCAP recording.

     What it holds is in docs/recordings.md: joint states in ROS 2's
    `sensor_msgs/msg/JointState` (CDR), transforms and a 3-D scene as Foxglove `FrameTransforms`
    and `SceneUpdate` (JSON), d̂, clearance, gain and safety as JSON channels with their JSON
    Schemas; one message per kept frame on each. **Bounded**: it holds the frames the history
    keeps (`GET /sessions/{id}/history`): every frame while the run is short; once more than
    1024 were taken, at most 1024 evenly thinned from step 0 (spacing `stride`, a power of two),
    always ending with the current frame; none before the first tick (a valid recording with
    channels and no messages). The scene draws the obstacles as the session describes them now.

    Args:
        id (str):

    Raises:
        errors.UnexpectedStatus: If the server returns an undocumented status code and Client.raise_on_unexpected_status is True.
        httpx.TimeoutException: If the request takes longer than Client.timeout.

    Returns:
        Response[ErrorBody | File]
    """

    kwargs = _get_kwargs(
        id=id,
    )

    response = await client.get_async_httpx_client().request(**kwargs)

    return _build_response(client=client, response=response)


async def asyncio(
    id: str,
    *,
    client: AuthenticatedClient,
) -> ErrorBody | File | None:
    """The session's kept frames as an MCAP recording.

     What it holds is in docs/recordings.md: joint states in ROS 2's
    `sensor_msgs/msg/JointState` (CDR), transforms and a 3-D scene as Foxglove `FrameTransforms`
    and `SceneUpdate` (JSON), d̂, clearance, gain and safety as JSON channels with their JSON
    Schemas; one message per kept frame on each. **Bounded**: it holds the frames the history
    keeps (`GET /sessions/{id}/history`): every frame while the run is short; once more than
    1024 were taken, at most 1024 evenly thinned from step 0 (spacing `stride`, a power of two),
    always ending with the current frame; none before the first tick (a valid recording with
    channels and no messages). The scene draws the obstacles as the session describes them now.

    Args:
        id (str):

    Raises:
        errors.UnexpectedStatus: If the server returns an undocumented status code and Client.raise_on_unexpected_status is True.
        httpx.TimeoutException: If the request takes longer than Client.timeout.

    Returns:
        ErrorBody | File
    """

    return (
        await asyncio_detailed(
            id=id,
            client=client,
        )
    ).parsed
