asyncapi: 3.0.0
info:
  title: nullspace session stream
  version: 0.1.0
  description: |
    The WebSocket of one session (docs/api.md). Text messages, JSON, tagged by `type`.
    The server sends `hello` first, then frames and events; a bad client message gets an
    `error` and the socket stays open. Frames go out with newest-frame semantics: a slow
    consumer gets the newest frame and `missed`, the number of frames (at its rate) that were
    replaced before it could take them — never a growing queue. A WebSocket ping (payload: the
    frame's sequence number, 8 bytes big-endian) follows each frame, and the next frame waits for
    its pong (which every WebSocket library sends when it reads the ping): so a frame never waits
    in the socket buffers behind older ones, and what a client reads is at most two periods of the
    session old plus its own delay (`serve --max-frame-age MS` lets more frames be in flight; a
    pong of u64::MAX opts out). Events are never dropped
    without a count: a subscriber more than 64 events behind gets `lagged` with the number it
    missed. An update of a realtime session that plays (obstacle, target, planner, joints) is
    answered at once by a frame marked `"replan": true` (FrameMessage): the next tick planned
    against the world as now known, without waiting for the tick. Client messages are strict: unknown fields, fields of another `type` and arrays in
    place of objects are refused with an `error` naming the field. Every close carries a code:
    1000 (session deleted or ended), 1001 (server shutting down), 1009 (a message over 1 MiB),
    1002/1007 (unreadable frames); a client's close is answered with a close frame. Schemas of Session, Frame,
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
      lagged: {$ref: '#/components/messages/lagged'}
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
      - $ref: '#/channels/stream/messages/lagged'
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
      name: hello
      title: Hello
      summary: "First message; the session as GET /sessions/{id} answers it."
      payload: {$ref: '#/components/schemas/HelloMessage'}
    frame:
      name: frame
      title: Frame
      summary: "One control period (every k-th with subscribe)."
      payload: {$ref: '#/components/schemas/FrameMessage'}
    event:
      name: event
      title: Event
      summary: "Something changed."
      description: |
        Among them: `overrun_started` when a realtime tick starts more than a period,
        max(Δt/speed, 1 ms), behind its schedule (each Frame has its own `late`), and
        `overrun_ended` once the ticks have been on schedule for a second or the session stops
        playing — one of each per overrun, however many ticks it lasts; `step_progress` every
        100 ms of a step request's computing (the request's answer ends it).
      payload: {$ref: '#/components/schemas/EventMessage'}
    lagged:
      name: lagged
      title: Lagged
      summary: "Events this subscriber was too slow to take (more than 64 behind): it will not get them; sent in their place, before the next event."
      payload: {$ref: '#/components/schemas/LaggedMessage'}
    error:
      name: error
      title: Error
      summary: "A client message was rejected (the socket stays open); `field` is the JSON path of the offending value in the message, empty for the message itself."
      payload: {$ref: '#/components/schemas/ErrorMessage'}
    subscribe:
      name: subscribe
      title: Subscribe
      summary: "Every k-th frame."
      payload: {$ref: '#/components/schemas/SubscribeMessage'}
    play:
      name: play
      title: Play
      summary: "Start ticking (realtime)."
      payload: {$ref: '#/components/schemas/PlayMessage'}
    pause:
      name: pause
      title: Pause
      summary: "Stop ticking."
      payload: {$ref: '#/components/schemas/PauseMessage'}
    reset:
      name: reset
      title: Reset
      summary: "Back to t = 0, paused."
      payload: {$ref: '#/components/schemas/ResetMessage'}
    speed:
      name: speed
      title: Speed
      summary: "A new speed factor."
      payload: {$ref: '#/components/schemas/SpeedMessage'}
    step:
      name: step
      title: Step
      summary: "Take ticks (lockstep or paused)."
      description: |
        Answered between ticks, as REST's step request: other messages of this connection wait
        for it (they are carried out in order), those of other connections and REST requests do
        not, and a pause, reset, DELETE or `POST /sessions/{id}/step/cancel` stops it.
      payload: {$ref: '#/components/schemas/StepMessage'}
    obstacle_put:
      name: obstacle_put
      title: ObstaclePut
      summary: "Add or replace an obstacle."
      payload: {$ref: '#/components/schemas/ObstaclePutMessage'}
    obstacle_patch:
      name: obstacle_patch
      title: ObstaclePatch
      summary: "Change an obstacle's pose and/or twist."
      payload: {$ref: '#/components/schemas/ObstaclePatchMessage'}
    obstacle_delete:
      name: obstacle_delete
      title: ObstacleDelete
      summary: "Remove an obstacle."
      payload: {$ref: '#/components/schemas/ObstacleDeleteMessage'}
    target:
      name: target
      title: Target
      summary: "Replace the target."
      payload: {$ref: '#/components/schemas/TargetMessage'}
    planner:
      name: planner
      title: Planner
      summary: "Change planner settings."
      payload: {$ref: '#/components/schemas/PlannerMessage'}
    joints:
      name: joints
      title: Joints
      summary: "Measured joint angles, rad."
      payload: {$ref: '#/components/schemas/JointsMessage'}
  schemas:
    HelloMessage:
      title: HelloMessage
      type: object
      required: [type, session]
      properties:
        type: {const: hello}
        session: {$ref: 'openapi.json#/components/schemas/Session'}
    FrameMessage:
      title: FrameMessage
      type: object
      required: [type, frame, missed]
      properties:
        type: {const: frame}
        frame: {$ref: 'openapi.json#/components/schemas/Frame'}
        missed: {type: integer, minimum: 0, description: "Frames dropped for this subscriber since its last frame: a newer one replaced them before it had taken (answered the ping after) the one before."}
        replan: {type: boolean, default: false, description: "Present (true) on a re-plan frame: a realtime session's answer to an update (obstacle, target, planner settings, measured joints) between two ticks. It is the next tick planned at once against the world as now known, at the session's current time: its `step` and `t` are the coming tick's, its `qdot` what that tick will command unless something changes again. It does not advance the session; the tick, when due, sends the same `step` again (that frame counts). A re-plan goes whatever the subscriber's rate and counts in no `missed`; `step` never decreases from frame to frame."}
    # BEGIN generated from server::events (UPDATE_ASYNCAPI=1 cargo test --test server_openapi)
    AlarmDetail:
      description: '`alarm_raised`, `alarm_cleared`: the tick where the alarm changed.'
      properties:
        active:
          default: null
          description: The frame's active pair (null without obstacles).
          oneOf:
          - $ref: openapi.json#/components/schemas/ActivePoint
          - type: 'null'
        d_min:
          description: The frame's least clearance, m (null without obstacles).
          format: double
          type:
          - number
          - 'null'
        step:
          description: The frame's step.
          format: uint64
          minimum: 0
          type: integer
      required:
      - step
      title: AlarmDetail
      type: object
    EventMessage:
      description: '`{"type": "event", "event": …, "t": …, "detail": …}`.'
      oneOf:
      - description: The alarm (clearance below the envelope) went on, at this tick.
        properties:
          detail:
            $ref: '#/components/schemas/AlarmDetail'
          event:
            const: alarm_raised
            type: string
        required:
        - event
        - detail
        title: AlarmRaisedEvent
        type: object
      - description: The alarm went off, at this tick.
        properties:
          detail:
            $ref: '#/components/schemas/AlarmDetail'
          event:
            const: alarm_cleared
            type: string
        required:
        - event
        - detail
        title: AlarmClearedEvent
        type: object
      - description: Played, paused, finished, reset, or a new speed.
        properties:
          detail:
            $ref: '#/components/schemas/StateChangedDetail'
          event:
            const: state_changed
            type: string
        required:
        - event
        - detail
        title: StateChangedEvent
        type: object
      - description: The session was deleted; the socket closes after this event (1000).
        properties:
          detail:
            $ref: '#/components/schemas/SessionDeletedDetail'
          event:
            const: session_deleted
            type: string
        required:
        - event
        - detail
        title: SessionDeletedEvent
        type: object
      - description: 'Planner settings changed: the patch as sent.'
        properties:
          detail:
            $ref: openapi.json#/components/schemas/PlannerPatch
          event:
            const: settings_changed
            type: string
        required:
        - event
        - detail
        title: SettingsChangedEvent
        type: object
      - description: An obstacle was added, replaced, patched or removed.
        properties:
          detail:
            $ref: '#/components/schemas/ObstaclesChangedDetail'
          event:
            const: obstacles_changed
            type: string
        required:
        - event
        - detail
        title: ObstaclesChangedEvent
        type: object
      - description: The target was replaced.
        properties:
          detail:
            $ref: '#/components/schemas/TargetChangedDetail'
          event:
            const: target_changed
            type: string
        required:
        - event
        - detail
        title: TargetChangedEvent
        type: object
      - description: |-
          A realtime tick started more than a period behind its schedule, the first of an
          overrun (the session computes slower than it plays); `overrun_ended` follows.
        properties:
          detail:
            $ref: '#/components/schemas/OverrunDetail'
          event:
            const: overrun_started
            type: string
        required:
        - event
        - detail
        title: OverrunStartedEvent
        type: object
      - description: The ticks have been on schedule for a second again (or the session stopped playing).
        properties:
          detail:
            $ref: '#/components/schemas/OverrunDetail'
          event:
            const: overrun_ended
            type: string
        required:
        - event
        - detail
        title: OverrunEndedEvent
        type: object
      - description: How far a step request is (every 100 ms of its computing); its answer ends it.
        properties:
          detail:
            $ref: '#/components/schemas/StepProgressDetail'
          event:
            const: step_progress
            type: string
        required:
        - event
        - detail
        title: StepProgressEvent
        type: object
      properties:
        t:
          description: Session time, s.
          format: double
          type: number
        type:
          const: event
          description: Always `event`.
      required:
      - type
      - t
      title: EventMessage
      type: object
    ObstacleChange:
      description: What happened to an obstacle.
      oneOf:
      - const: added
        description: PUT of a new id.
        type: string
      - const: replaced
        description: PUT of an existing id.
        type: string
      - const: patched
        description: PATCH.
        type: string
      - const: removed
        description: DELETE.
        type: string
      title: ObstacleChange
    ObstaclesChangedDetail:
      description: '`obstacles_changed`.'
      properties:
        change:
          $ref: '#/components/schemas/ObstacleChange'
          description: What happened to it.
        id:
          description: The obstacle's id.
          type: string
      required:
      - id
      - change
      title: ObstaclesChangedDetail
      type: object
    OverrunDetail:
      description: '`overrun_started`, `overrun_ended`: an overrun so far (at its start: its first tick).'
      properties:
        dropped:
          description: Ticks the clock dropped (not taken) in it, as the catch-up limit gave them up.
          format: uint64
          minimum: 0
          type: integer
        max_late:
          description: The largest lateness of a tick in the overrun (`Frame.late`), s.
          format: double
          type: number
        period:
          description: 'The period a tick may start late by, s: max(Δt/speed, 1 ms).'
          format: double
          type: number
        step:
          description: 'The frame''s step: the first overrun tick''s, or the last tick''s at the end.'
          format: uint64
          minimum: 0
          type: integer
        ticks:
          description: Ticks that started more than `period` late.
          format: uint64
          minimum: 0
          type: integer
      required:
      - step
      - period
      - max_late
      - ticks
      - dropped
      title: OverrunDetail
      type: object
    SessionDeletedDetail:
      description: '`session_deleted`.'
      properties:
        id:
          description: The session's id.
          type: string
      required:
      - id
      title: SessionDeletedDetail
      type: object
    StateChangedDetail:
      description: '`state_changed`.'
      properties:
        reset:
          description: Present (true) only when the session was reset to t = 0.
          type: boolean
        speed:
          description: The speed factor now.
          format: double
          type: number
        state:
          $ref: openapi.json#/components/schemas/RunState
          description: The state now.
      required:
      - state
      - speed
      title: StateChangedDetail
      type: object
    StepProgressDetail:
      description: '`step_progress`: a step request under way.'
      properties:
        requested:
          description: Ticks it asked for.
          format: uint32
          minimum: 0
          type: integer
        step:
          description: The current frame's step.
          format: uint64
          minimum: 0
          type: integer
        taken:
          description: Ticks the request has taken.
          format: uint32
          minimum: 0
          type: integer
      required:
      - step
      - taken
      - requested
      title: StepProgressDetail
      type: object
    TargetChangedDetail:
      description: '`target_changed`: no detail (`{}`); the session has the new target.'
      title: TargetChangedDetail
      type: object
    # END generated from server::events
    LaggedMessage:
      title: LaggedMessage
      type: object
      required: [type, missed_events]
      properties:
        type: {const: lagged}
        missed_events: {type: integer, minimum: 1, description: Events dropped for this subscriber since the last one it got.}
    ErrorMessage:
      title: ErrorMessage
      type: object
      required: [type, error]
      properties:
        type: {const: error}
        error: {$ref: 'openapi.json#/components/schemas/ErrorDetail'}
    SubscribeMessage:
      title: SubscribeMessage
      type: object
      additionalProperties: false
      required: [type]
      properties:
        type: {const: subscribe}
        every: {type: integer, minimum: 1, maximum: 1000000, default: 1, description: Every k-th frame (default 1).}
        fields:
          type: array
          description: "The Frame members this subscriber's frames carry (each whole, with the values of the whole Frame; `t` always): a compact stream (docs/server.md). Absent: every member. Each selection subscribed to a session is written once per tick for all its subscribers; it applies from the next frame on (the frame in between may be whole)."
          items: {enum: [t, step, q, qdot, d_hat, d_min, active, k, clearance, d_hat_point, clearance_link, ee, target, ee_error, obstacles, alarm, alarm_reason, tracking, sigma_min, damping, rate_scale, key_points, link_points, safety, base, late, joint_limit]}
    PlayMessage:
      title: PlayMessage
      type: object
      additionalProperties: false
      required: [type]
      properties:
        type: {const: play}
    PauseMessage:
      title: PauseMessage
      type: object
      additionalProperties: false
      required: [type]
      properties:
        type: {const: pause}
    ResetMessage:
      title: ResetMessage
      type: object
      additionalProperties: false
      required: [type]
      properties:
        type: {const: reset}
    SpeedMessage:
      title: SpeedMessage
      type: object
      additionalProperties: false
      required: [type, speed]
      properties:
        type: {const: speed}
        speed: {type: number, exclusiveMinimum: 0, maximum: 100}
    StepMessage:
      title: StepMessage
      type: object
      additionalProperties: false
      required: [type, steps]
      properties:
        type: {const: step}
        steps: {type: integer, minimum: 1, maximum: 100000}
    ObstaclePutMessage:
      title: ObstaclePutMessage
      type: object
      additionalProperties: false
      required: [type, id, obstacle]
      properties:
        type: {const: obstacle_put}
        id: {type: string}
        obstacle: {$ref: 'openapi.json#/components/schemas/ObstacleSpec'}
    ObstaclePatchMessage:
      title: ObstaclePatchMessage
      type: object
      additionalProperties: false
      required: [type, id]
      properties:
        type: {const: obstacle_patch}
        id: {type: string}
        pose: {$ref: 'openapi.json#/components/schemas/PoseSpec'}
        twist: {$ref: 'openapi.json#/components/schemas/TwistSpec'}
        t: {type: number, description: Session time of the pose, s.}
    ObstacleDeleteMessage:
      title: ObstacleDeleteMessage
      type: object
      additionalProperties: false
      required: [type, id]
      properties:
        type: {const: obstacle_delete}
        id: {type: string}
    TargetMessage:
      title: TargetMessage
      type: object
      additionalProperties: false
      required: [type, target]
      properties:
        type: {const: target}
        target: {$ref: 'openapi.json#/components/schemas/TargetSpec'}
    PlannerMessage:
      title: PlannerMessage
      type: object
      additionalProperties: false
      required: [type, planner]
      properties:
        type: {const: planner}
        planner: {$ref: 'openapi.json#/components/schemas/PlannerPatch'}
    JointsMessage:
      title: JointsMessage
      type: object
      additionalProperties: false
      required: [type, q]
      properties:
        type: {const: joints}
        q: {type: array, items: {type: number}, minItems: 6, maxItems: 12, description: "Θ, rad, one per joint of the session's arm"}
