from http import HTTPStatus
from typing import Any
from urllib.parse import quote

import httpx

from ... import errors
from ...client import AuthenticatedClient, Client
from ...models.error_body import ErrorBody
from ...models.step_request import StepRequest
from ...models.step_response import StepResponse
from ...types import Response


def _get_kwargs(
    id: str,
    *,
    body: StepRequest,
) -> dict[str, Any]:
    headers: dict[str, Any] = {}

    _kwargs: dict[str, Any] = {
        "method": "post",
        "url": "/api/v1/sessions/{id}/step".format(
            id=quote(str(id), safe=""),
        ),
    }

    _kwargs["json"] = body.to_dict()

    headers["Content-Type"] = "application/json"

    _kwargs["headers"] = headers
    return _kwargs


def _parse_response(
    *, client: AuthenticatedClient | Client, response: httpx.Response
) -> ErrorBody | StepResponse | None:
    if response.status_code == 200:
        response_200 = StepResponse.from_dict(response.json())

        return response_200

    if response.status_code == 400:
        response_400 = ErrorBody.from_dict(response.json())

        return response_400

    if response.status_code == 401:
        response_401 = ErrorBody.from_dict(response.json())

        return response_401

    if response.status_code == 404:
        response_404 = ErrorBody.from_dict(response.json())

        return response_404

    if response.status_code == 409:
        response_409 = ErrorBody.from_dict(response.json())

        return response_409

    if response.status_code == 422:
        response_422 = ErrorBody.from_dict(response.json())

        return response_422

    if response.status_code == 503:
        response_503 = ErrorBody.from_dict(response.json())

        return response_503

    if client.raise_on_unexpected_status:
        raise errors.UnexpectedStatus(response.status_code, response.content)
    else:
        return None


def _build_response(
    *, client: AuthenticatedClient | Client, response: httpx.Response
) -> Response[ErrorBody | StepResponse]:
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
    body: StepRequest,
) -> Response[ErrorBody | StepResponse]:
    """Takes ticks (lockstep sessions, or paused realtime ones); answers the last frame.

     The ticks are taken a few milliseconds of computing at a time, the session answering other
    requests in between (GET, updates, which apply from the next tick, pause, DELETE), so a long
    request holds nothing up. `GET /sessions/{id}` shows it under way (`stepping`), and its
    stream gets `step_progress` every 100 ms. A second request waits for the first. A cancel
    (`POST /sessions/{id}/step/cancel`), pause, reset or DELETE stops it: it then answers 200
    with the ticks it took and `stopped` naming why.

    Args:
        id (str):
        body (StepRequest): `POST /sessions/{id}/step`.

    Raises:
        errors.UnexpectedStatus: If the server returns an undocumented status code and Client.raise_on_unexpected_status is True.
        httpx.TimeoutException: If the request takes longer than Client.timeout.

    Returns:
        Response[ErrorBody | StepResponse]
    """

    kwargs = _get_kwargs(
        id=id,
        body=body,
    )

    response = client.get_httpx_client().request(
        **kwargs,
    )

    return _build_response(client=client, response=response)


def sync(
    id: str,
    *,
    client: AuthenticatedClient,
    body: StepRequest,
) -> ErrorBody | StepResponse | None:
    """Takes ticks (lockstep sessions, or paused realtime ones); answers the last frame.

     The ticks are taken a few milliseconds of computing at a time, the session answering other
    requests in between (GET, updates, which apply from the next tick, pause, DELETE), so a long
    request holds nothing up. `GET /sessions/{id}` shows it under way (`stepping`), and its
    stream gets `step_progress` every 100 ms. A second request waits for the first. A cancel
    (`POST /sessions/{id}/step/cancel`), pause, reset or DELETE stops it: it then answers 200
    with the ticks it took and `stopped` naming why.

    Args:
        id (str):
        body (StepRequest): `POST /sessions/{id}/step`.

    Raises:
        errors.UnexpectedStatus: If the server returns an undocumented status code and Client.raise_on_unexpected_status is True.
        httpx.TimeoutException: If the request takes longer than Client.timeout.

    Returns:
        ErrorBody | StepResponse
    """

    return sync_detailed(
        id=id,
        client=client,
        body=body,
    ).parsed


async def asyncio_detailed(
    id: str,
    *,
    client: AuthenticatedClient,
    body: StepRequest,
) -> Response[ErrorBody | StepResponse]:
    """Takes ticks (lockstep sessions, or paused realtime ones); answers the last frame.

     The ticks are taken a few milliseconds of computing at a time, the session answering other
    requests in between (GET, updates, which apply from the next tick, pause, DELETE), so a long
    request holds nothing up. `GET /sessions/{id}` shows it under way (`stepping`), and its
    stream gets `step_progress` every 100 ms. A second request waits for the first. A cancel
    (`POST /sessions/{id}/step/cancel`), pause, reset or DELETE stops it: it then answers 200
    with the ticks it took and `stopped` naming why.

    Args:
        id (str):
        body (StepRequest): `POST /sessions/{id}/step`.

    Raises:
        errors.UnexpectedStatus: If the server returns an undocumented status code and Client.raise_on_unexpected_status is True.
        httpx.TimeoutException: If the request takes longer than Client.timeout.

    Returns:
        Response[ErrorBody | StepResponse]
    """

    kwargs = _get_kwargs(
        id=id,
        body=body,
    )

    response = await client.get_async_httpx_client().request(**kwargs)

    return _build_response(client=client, response=response)


async def asyncio(
    id: str,
    *,
    client: AuthenticatedClient,
    body: StepRequest,
) -> ErrorBody | StepResponse | None:
    """Takes ticks (lockstep sessions, or paused realtime ones); answers the last frame.

     The ticks are taken a few milliseconds of computing at a time, the session answering other
    requests in between (GET, updates, which apply from the next tick, pause, DELETE), so a long
    request holds nothing up. `GET /sessions/{id}` shows it under way (`stepping`), and its
    stream gets `step_progress` every 100 ms. A second request waits for the first. A cancel
    (`POST /sessions/{id}/step/cancel`), pause, reset or DELETE stops it: it then answers 200
    with the ticks it took and `stopped` naming why.

    Args:
        id (str):
        body (StepRequest): `POST /sessions/{id}/step`.

    Raises:
        errors.UnexpectedStatus: If the server returns an undocumented status code and Client.raise_on_unexpected_status is True.
        httpx.TimeoutException: If the request takes longer than Client.timeout.

    Returns:
        ErrorBody | StepResponse
    """

    return (
        await asyncio_detailed(
            id=id,
            client=client,
            body=body,
        )
    ).parsed
