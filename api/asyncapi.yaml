asyncapi: 3.0.0
info:
  title: nullspace session stream
  version: 0.1.0
  description: |
    The WebSocket of one session (docs/api.md). Text messages, JSON, tagged by `type`.
    The server sends `hello` first, then frames and events; a bad client message gets an
    `error` and the socket stays open. Frames go out with newest-frame semantics: a slow
    consumer gets the newest frame and `missed`, the number of frames (at its rate) that were
    replaced before it could take them — never a growing queue. Schemas of Session, Frame,
    ObstacleSpec, TargetSpec, PlannerPatch, PoseSpec and TwistSpec are those of api/openapi.json.
servers:
  local:
    host: 127.0.0.1:8080
    protocol: ws
    description: "`nullspace serve`; with a token, pass `Authorization: Bearer` or (browsers) `?token=`, percent-encoded; Host and Origin are checked (docs/security.md)."
channels:
  stream:
    address: /api/v1/sessions/{id}/stream
    parameters:
      id:
        description: Session id (UUID v4).
    messages:
      hello: {$ref: '#/components/messages/hello'}
      frame: {$ref: '#/components/messages/frame'}
      event: {$ref: '#/components/messages/event'}
      error: {$ref: '#/components/messages/error'}
      subscribe: {$ref: '#/components/messages/subscribe'}
      play: {$ref: '#/components/messages/play'}
      pause: {$ref: '#/components/messages/pause'}
      reset: {$ref: '#/components/messages/reset'}
      speed: {$ref: '#/components/messages/speed'}
      step: {$ref: '#/components/messages/step'}
      obstacle_put: {$ref: '#/components/messages/obstacle_put'}
      obstacle_patch: {$ref: '#/components/messages/obstacle_patch'}
      obstacle_delete: {$ref: '#/components/messages/obstacle_delete'}
      target: {$ref: '#/components/messages/target'}
      planner: {$ref: '#/components/messages/planner'}
      joints: {$ref: '#/components/messages/joints'}
operations:
  receiveFromServer:
    action: receive
    channel: {$ref: '#/channels/stream'}
    summary: What a subscriber receives.
    messages:
      - $ref: '#/channels/stream/messages/hello'
      - $ref: '#/channels/stream/messages/frame'
      - $ref: '#/channels/stream/messages/event'
      - $ref: '#/channels/stream/messages/error'
  sendToServer:
    action: send
    channel: {$ref: '#/channels/stream'}
    summary: What a client may send (the same updates as REST).
    messages:
      - $ref: '#/channels/stream/messages/subscribe'
      - $ref: '#/channels/stream/messages/play'
      - $ref: '#/channels/stream/messages/pause'
      - $ref: '#/channels/stream/messages/reset'
      - $ref: '#/channels/stream/messages/speed'
      - $ref: '#/channels/stream/messages/step'
      - $ref: '#/channels/stream/messages/obstacle_put'
      - $ref: '#/channels/stream/messages/obstacle_patch'
      - $ref: '#/channels/stream/messages/obstacle_delete'
      - $ref: '#/channels/stream/messages/target'
      - $ref: '#/channels/stream/messages/planner'
      - $ref: '#/channels/stream/messages/joints'
components:
  messages:
    hello:
      summary: First message; the session as GET /sessions/{id} answers it.
      payload:
        type: object
        required: [type, session]
        properties:
          type: {const: hello}
          session: {$ref: 'openapi.json#/components/schemas/Session'}
    frame:
      summary: One control period (every k-th with subscribe).
      payload:
        type: object
        required: [type, frame, missed]
        properties:
          type: {const: frame}
          frame: {$ref: 'openapi.json#/components/schemas/Frame'}
          missed: {type: integer, minimum: 0, description: Frames dropped for this subscriber since its last frame.}
    event:
      summary: Something changed.
      payload:
        type: object
        required: [type, event, t, detail]
        properties:
          type: {const: event}
          event:
            type: string
            enum: [alarm_raised, alarm_cleared, state_changed, session_deleted, settings_changed, obstacles_changed, target_changed]
          t: {type: number, description: Session time, s.}
          detail:
            type: object
            description: |
              alarm_*: {step, d_min, active}; state_changed: {state, speed, reset?};
              obstacles_changed: {id, change: added|replaced|patched|removed};
              settings_changed: the PlannerPatch; session_deleted: {id}; target_changed: {}.
    error:
      summary: A client message was rejected (the socket stays open).
      payload:
        type: object
        required: [type, error]
        properties:
          type: {const: error}
          error: {$ref: 'openapi.json#/components/schemas/ErrorDetail'}
    subscribe:
      payload:
        type: object
        required: [type, every]
        properties:
          type: {const: subscribe}
          every: {type: integer, minimum: 1, maximum: 1000000, description: Every k-th frame (default 1).}
    play:
      payload: {type: object, required: [type], properties: {type: {const: play}}}
    pause:
      payload: {type: object, required: [type], properties: {type: {const: pause}}}
    reset:
      payload: {type: object, required: [type], properties: {type: {const: reset}}}
    speed:
      payload:
        type: object
        required: [type, speed]
        properties:
          type: {const: speed}
          speed: {type: number, exclusiveMinimum: 0, maximum: 100}
    step:
      payload:
        type: object
        required: [type, steps]
        properties:
          type: {const: step}
          steps: {type: integer, minimum: 1, maximum: 100000}
    obstacle_put:
      payload:
        type: object
        required: [type, id, obstacle]
        properties:
          type: {const: obstacle_put}
          id: {type: string}
          obstacle: {$ref: 'openapi.json#/components/schemas/ObstacleSpec'}
    obstacle_patch:
      payload:
        type: object
        required: [type, id]
        properties:
          type: {const: obstacle_patch}
          id: {type: string}
          pose: {$ref: 'openapi.json#/components/schemas/PoseSpec'}
          twist: {$ref: 'openapi.json#/components/schemas/TwistSpec'}
          t: {type: number, description: Session time of the pose, s.}
    obstacle_delete:
      payload:
        type: object
        required: [type, id]
        properties:
          type: {const: obstacle_delete}
          id: {type: string}
    target:
      payload:
        type: object
        required: [type, target]
        properties:
          type: {const: target}
          target: {$ref: 'openapi.json#/components/schemas/TargetSpec'}
    planner:
      payload:
        type: object
        required: [type, planner]
        properties:
          type: {const: planner}
          planner: {$ref: 'openapi.json#/components/schemas/PlannerPatch'}
    joints:
      payload:
        type: object
        required: [type, q]
        properties:
          type: {const: joints}
          q: {type: array, items: {type: number}, minItems: 7, maxItems: 7}
