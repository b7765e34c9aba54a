from http import HTTPStatus
from typing import Any
from urllib.parse import quote

import httpx

from ... import errors
from ...client import AuthenticatedClient, Client
from ...models.error_body import ErrorBody
from ...models.obstacle_patch import ObstaclePatch
from ...models.obstacle_response import ObstacleResponse
from ...types import Response


def _get_kwargs(
    id: str,
    oid: str,
    *,
    body: ObstaclePatch,
) -> dict[str, Any]:
    headers: dict[str, Any] = {}

    _kwargs: dict[str, Any] = {
        "method": "patch",
        "url": "/api/v1/sessions/{id}/obstacles/{oid}".format(
            id=quote(str(id), safe=""),
            oid=quote(str(oid), safe=""),
        ),
    }

    _kwargs["json"] = body.to_dict()

    headers["Content-Type"] = "application/json"

    _kwargs["headers"] = headers
    return _kwargs


def _parse_response(
    *, client: AuthenticatedClient | Client, response: httpx.Response
) -> ErrorBody | ObstacleResponse | None:
    if response.status_code == 200:
        response_200 = ObstacleResponse.from_dict(response.json())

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
) -> Response[ErrorBody | ObstacleResponse]:
    return Response(
        status_code=HTTPStatus(response.status_code),
        content=response.content,
        headers=response.headers,
        parsed=_parse_response(client=client, response=response),
    )


def sync_detailed(
    id: str,
    oid: str,
    *,
    client: AuthenticatedClient,
    body: ObstaclePatch,
) -> Response[ErrorBody | ObstacleResponse]:
    """Changes an obstacle's pose and/or twist at session time `t`. A pose without a twist
    estimates the twist from the previous pose update: v = Δp/Δt, ω = log(R_new·R_oldᵀ)/Δt
    (a pose stops a waypoint motion); a twist without a pose sets a waypoint obstacle off from
    where its waypoints have brought it, which becomes its spec's `pose`.

    Args:
        id (str):
        oid (str):
        body (ObstaclePatch): `PATCH …/obstacles/{oid}`: a new pose and/or twist, at session time
            `t`.

    Raises:
        errors.UnexpectedStatus: If the server returns an undocumented status code and Client.raise_on_unexpected_status is True.
        httpx.TimeoutException: If the request takes longer than Client.timeout.

    Returns:
        Response[ErrorBody | ObstacleResponse]
    """

    kwargs = _get_kwargs(
        id=id,
        oid=oid,
        body=body,
    )

    response = client.get_httpx_client().request(
        **kwargs,
    )

    return _build_response(client=client, response=response)


def sync(
    id: str,
    oid: str,
    *,
    client: AuthenticatedClient,
    body: ObstaclePatch,
) -> ErrorBody | ObstacleResponse | None:
    """Changes an obstacle's pose and/or twist at session time `t`. A pose without a twist
    estimates the twist from the previous pose update: v = Δp/Δt, ω = log(R_new·R_oldᵀ)/Δt
    (a pose stops a waypoint motion); a twist without a pose sets a waypoint obstacle off from
    where its waypoints have brought it, which becomes its spec's `pose`.

    Args:
        id (str):
        oid (str):
        body (ObstaclePatch): `PATCH …/obstacles/{oid}`: a new pose and/or twist, at session time
            `t`.

    Raises:
        errors.UnexpectedStatus: If the server returns an undocumented status code and Client.raise_on_unexpected_status is True.
        httpx.TimeoutException: If the request takes longer than Client.timeout.

    Returns:
        ErrorBody | ObstacleResponse
    """

    return sync_detailed(
        id=id,
        oid=oid,
        client=client,
        body=body,
    ).parsed


async def asyncio_detailed(
    id: str,
    oid: str,
    *,
    client: AuthenticatedClient,
    body: ObstaclePatch,
) -> Response[ErrorBody | ObstacleResponse]:
    """Changes an obstacle's pose and/or twist at session time `t`. A pose without a twist
    estimates the twist from the previous pose update: v = Δp/Δt, ω = log(R_new·R_oldᵀ)/Δt
    (a pose stops a waypoint motion); a twist without a pose sets a waypoint obstacle off from
    where its waypoints have brought it, which becomes its spec's `pose`.

    Args:
        id (str):
        oid (str):
        body (ObstaclePatch): `PATCH …/obstacles/{oid}`: a new pose and/or twist, at session time
            `t`.

    Raises:
        errors.UnexpectedStatus: If the server returns an undocumented status code and Client.raise_on_unexpected_status is True.
        httpx.TimeoutException: If the request takes longer than Client.timeout.

    Returns:
        Response[ErrorBody | ObstacleResponse]
    """

    kwargs = _get_kwargs(
        id=id,
        oid=oid,
        body=body,
    )

    response = await client.get_async_httpx_client().request(**kwargs)

    return _build_response(client=client, response=response)


async def asyncio(
    id: str,
    oid: str,
    *,
    client: AuthenticatedClient,
    body: ObstaclePatch,
) -> ErrorBody | ObstacleResponse | None:
    """Changes an obstacle's pose and/or twist at session time `t`. A pose without a twist
    estimates the twist from the previous pose update: v = Δp/Δt, ω = log(R_new·R_oldᵀ)/Δt
    (a pose stops a waypoint motion); a twist without a pose sets a waypoint obstacle off from
    where its waypoints have brought it, which becomes its spec's `pose`.

    Args:
        id (str):
        oid (str):
        body (ObstaclePatch): `PATCH …/obstacles/{oid}`: a new pose and/or twist, at session time
            `t`.

    Raises:
        errors.UnexpectedStatus: If the server returns an undocumented status code and Client.raise_on_unexpected_status is True.
        httpx.TimeoutException: If the request takes longer than Client.timeout.

    Returns:
        ErrorBody | ObstacleResponse
    """

    return (
        await asyncio_detailed(
            id=id,
            oid=oid,
            client=client,
            body=body,
        )
    ).parsed
