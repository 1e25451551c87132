openapi: 3.1.0
info:
  title: implicit-goals
  version: 0.1.0
  license: {name: MIT, identifier: MIT}
  summary: Finds what a user wanted but never said, and plans a policy that honours it.
  description: |
    Post a robot model and possible human models; the service finds every
    human bottleneck (candidate implicit subgoal), works out which sets of
    them the robot can guarantee, asks the fewest yes/no questions in
    expectation, and returns a policy honouring every true implicit
    subgoal, or says that none exists and why. Every 4xx and 5xx answer is
    an RFC 9457 problem body (`application/problem+json`).

    Assistant back ends can use the same sessions through the Model Context
    Protocol at `/mcp` (streamable HTTP, behind the same token and body
    limit): its five tools (create_session, next_question, answer,
    get_session, get_policy) take and give the schemas below, and
    `tools/list` describes them. MCP's own specification describes the
    route, so it has no entry under `paths`.
servers:
  - url: http://127.0.0.1:8080
tags:
  - name: sessions
    description: One person's task, from the models posted to the policy.
  - name: scenarios
    description: One task computed once and put to many people, with its study data.
  - name: service
    description: Whether the service runs, and this description.
  - name: page
    description: The web page and its assets.
security:
  - {}
  - bearer: []
paths:
  /v1/sessions:
    post:
      operationId: createSession
      tags: [sessions]
      summary: Validate models, store the session and start computing it.
      description: |
        With `Idempotency-Key`, a repeat of the same body with the same key
        within 24 hours answers with the same session (no new one); the
        same key with another body is a `422`. A body naming a `scenario`
        starts a session of it instead: no computation of its own, `201`
        once the scenario is computed (the session already awaits an
        answer), `202` while it computes (the session follows it), a `404`
        at `/scenario` for an unknown one, a `409` for one that failed, for
        a closed one (`type` `…:scenario-closed`) and for a full one
        (`…:scenario-full`), a `422` at `/consent` without consent where
        the scenario asks for it, a `429` past its joins a minute. A
        participant who joined before (the same `participant`) gets their
        session again: `200`. A session of a scenario may be started with
        the scenario's join key;
        any other, by the operator only. Every answer that creates or
        resumes a session carries its `session_key`, the key that opens
        that session alone; it is given nowhere else.
      parameters:
        - name: Idempotency-Key
          in: header
          required: false
          description: 1 to 255 visible ASCII characters; anything else is a 400.
          schema: {type: string, minLength: 1, maxLength: 255, pattern: '^[!-~]+$'}
      requestBody:
        required: true
        content:
          application/json:
            schema:
              oneOf:
                - {$ref: '#/components/schemas/SessionRequest'}
                - {$ref: '#/components/schemas/ScenarioSessionRequest'}
            example:
              robot:
                states: [home, park, square, museum]
                start: home
                goals: [museum]
                transitions:
                  - {from: home, action: walk, outcomes: {park: 1.0}}
                  - {from: home, action: bus, outcomes: {square: 1.0}}
                  - {from: park, action: walk, outcomes: {museum: 1.0}}
                  - {from: square, action: walk, outcomes: {museum: 1.0}}
              humans:
                - transitions:
                    - {from: home, action: walk, outcomes: {park: 1.0}}
                    - {from: park, action: walk, outcomes: {museum: 1.0}}
                - transitions:
                    - {from: home, action: bus, outcomes: {square: 1.0}}
                    - {from: square, action: walk, outcomes: {museum: 1.0}}
      responses:
        '200':
          description: The participant joined this scenario before (the same `participant`) - their session, whatever its status, with a new `session_key`.
          headers:
            Location:
              description: The session's URL.
              schema: {type: string}
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Session'}
        '201':
          description: A session of a computed scenario, ready at once.
          headers:
            Location:
              description: The session's URL.
              schema: {type: string}
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Session'}
        '202':
          description: Stored and queued; poll the session or its query.
          headers:
            Location:
              description: The session's URL.
              schema: {type: string}
            Retry-After:
              description: Seconds to wait before polling again (always 1).
              schema: {type: string}
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Session'}
          links:
            GetSession:
              operationId: getSession
              parameters: {id: '$response.body#/id'}
            GetQuery:
              operationId: getQuery
              parameters: {id: '$response.body#/id'}
            PostAnswer:
              operationId: postAnswer
              parameters: {id: '$response.body#/id'}
            GetPolicy:
              operationId: getPolicy
              parameters: {id: '$response.body#/id'}
            DeleteSession:
              operationId: deleteSession
              parameters: {id: '$response.body#/id'}
            GetRequest:
              operationId: getRequest
              parameters: {id: '$response.body#/id'}
            GetQuestions:
              operationId: getQuestions
              parameters: {id: '$response.body#/id'}
        '400': {$ref: '#/components/responses/Malformed'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '404': {$ref: '#/components/responses/NotFound'}
        '409': {$ref: '#/components/responses/Conflict'}
        '413': {$ref: '#/components/responses/TooLarge'}
        '415': {$ref: '#/components/responses/UnsupportedMediaType'}
        '422': {$ref: '#/components/responses/Invalid'}
        '429': {$ref: '#/components/responses/TooManyJoins'}
        '500': {$ref: '#/components/responses/Internal'}
        '503': {$ref: '#/components/responses/Unavailable'}
  /v1/sessions/{id}:
    parameters:
      - $ref: '#/components/parameters/SessionId'
    get:
      operationId: getSession
      tags: [sessions]
      summary: The session, with whatever is known so far.
      description: |
        With a wait, the request is held while the session is queued or
        computing, or, with `If-None-Match`, until the body changes; then
        (or when the wait is over) it is answered as without one.
      parameters:
        - $ref: '#/components/parameters/Wait'
        - $ref: '#/components/parameters/Prefer'
        - name: If-None-Match
          in: header
          required: false
          description: An `ETag` of this session; while it is current the answer is a 304.
          schema: {type: string}
      responses:
        '200':
          description: The session.
          headers:
            ETag:
              description: Changes exactly when the session body changes.
              schema: {type: string}
            Cache-Control:
              description: '`no-cache`, as on every `/v1` response: a browser asks again (with its tag) before it reuses a body.'
              schema: {type: string, const: no-cache}
            Preference-Applied: {$ref: '#/components/headers/PreferenceApplied'}
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Session'}
        '304':
          description: Not modified; `If-None-Match` names the current `ETag`.
          headers:
            ETag:
              description: The current tag.
              schema: {type: string}
            Preference-Applied: {$ref: '#/components/headers/PreferenceApplied'}
        '400': {$ref: '#/components/responses/Malformed'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '404': {$ref: '#/components/responses/NotFound'}
        '500': {$ref: '#/components/responses/Internal'}
        '503': {$ref: '#/components/responses/Unavailable'}
    delete:
      operationId: deleteSession
      tags: [sessions]
      summary: Delete the session and its answers.
      description: 'Deletes the session, its answers and its keys at once; a computation of it stops and stores nothing.'
      responses:
        '204':
          description: Deleted.
        '400': {$ref: '#/components/responses/Malformed'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '404': {$ref: '#/components/responses/NotFound'}
        '500': {$ref: '#/components/responses/Internal'}
        '503': {$ref: '#/components/responses/Unavailable'}
  /v1/sessions/{id}/query:
    parameters:
      - $ref: '#/components/parameters/SessionId'
    get:
      operationId: getQuery
      tags: [sessions]
      summary: The next question to put to the user.
      description: With a wait, the request is held while the session is queued or computing.
      parameters:
        - $ref: '#/components/parameters/Wait'
        - $ref: '#/components/parameters/Prefer'
      responses:
        '200':
          description: The next query.
          headers:
            Preference-Applied: {$ref: '#/components/headers/PreferenceApplied'}
          content:
            application/json:
              schema: {$ref: '#/components/schemas/NextQuery'}
        '202':
          description: Still queued or computing; the body is the session.
          headers:
            Retry-After:
              description: Seconds to wait before polling again.
              schema: {type: string}
            Preference-Applied: {$ref: '#/components/headers/PreferenceApplied'}
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Session'}
        '400': {$ref: '#/components/responses/Malformed'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '404': {$ref: '#/components/responses/NotFound'}
        '409': {$ref: '#/components/responses/Conflict'}
        '500': {$ref: '#/components/responses/Internal'}
        '503': {$ref: '#/components/responses/Unavailable'}
  /v1/sessions/{id}/answers:
    parameters:
      - $ref: '#/components/parameters/SessionId'
    post:
      operationId: postAnswer
      tags: [sessions]
      summary: Answer a question about any candidate not yet answered.
      description: |
        The answer is committed before the `200`. Repeating an answer is a
        no-op; contradicting one is a `409` whose detail names the `PUT`
        that changes it.
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: '#/components/schemas/AnswerRequest'}
      responses:
        '200':
          description: The session after the answer.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Session'}
        '400': {$ref: '#/components/responses/Malformed'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '404': {$ref: '#/components/responses/NotFound'}
        '409': {$ref: '#/components/responses/Conflict'}
        '413': {$ref: '#/components/responses/TooLarge'}
        '415': {$ref: '#/components/responses/UnsupportedMediaType'}
        '422': {$ref: '#/components/responses/Invalid'}
        '500': {$ref: '#/components/responses/Internal'}
        '503': {$ref: '#/components/responses/Unavailable'}
  /v1/sessions/{id}/answers/{state}:
    parameters:
      - $ref: '#/components/parameters/SessionId'
      - name: state
        in: path
        required: true
        description: A candidate's id.
        schema: {type: string}
    put:
      operationId: changeAnswer
      tags: [sessions]
      summary: Set the answer about a candidate, replacing any before.
      description: |
        For a person who misclicked or changed their mind. The session goes
        on from its answers as they are now: a finished session that the
        change reopens awaits an answer again. The replaced answer stays in
        the study data with `replaced_at`. Setting the answer a candidate
        already has is a no-op. With `If-Match`, the change is made only
        if the session's `ETag` is still that one (`412` otherwise).
      parameters:
        - $ref: '#/components/parameters/IfMatch'
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: '#/components/schemas/AnswerChange'}
      responses:
        '200':
          description: The session after the change.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Session'}
        '400': {$ref: '#/components/responses/Malformed'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '404': {$ref: '#/components/responses/NotFound'}
        '409': {$ref: '#/components/responses/Conflict'}
        '412': {$ref: '#/components/responses/Stale'}
        '413': {$ref: '#/components/responses/TooLarge'}
        '415': {$ref: '#/components/responses/UnsupportedMediaType'}
        '422': {$ref: '#/components/responses/Invalid'}
        '500': {$ref: '#/components/responses/Internal'}
        '503': {$ref: '#/components/responses/Unavailable'}
    delete:
      operationId: withdrawAnswer
      tags: [sessions]
      summary: Withdraw the answer about a candidate, which is unknown again.
      description: |
        The withdrawn answer stays in the study data with `replaced_at`;
        the session goes on without it, a finished session that it
        reopens awaiting an answer again. Withdrawing where there is no
        answer is a no-op. With `If-Match`, as for `PUT`.
      parameters:
        - $ref: '#/components/parameters/IfMatch'
      responses:
        '200':
          description: The session after the change.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Session'}
        '400': {$ref: '#/components/responses/Malformed'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '404': {$ref: '#/components/responses/NotFound'}
        '409': {$ref: '#/components/responses/Conflict'}
        '412': {$ref: '#/components/responses/Stale'}
        '500': {$ref: '#/components/responses/Internal'}
        '503': {$ref: '#/components/responses/Unavailable'}
  /v1/sessions/{id}/policy:
    parameters:
      - $ref: '#/components/parameters/SessionId'
    get:
      operationId: getPolicy
      tags: [sessions]
      summary: The outcome with its policy, once finished.
      description: 'Once finished, the session''s `outcome` alone: the policy''s rules, its route and its chances; a `409` before.'
      responses:
        '200':
          description: The outcome.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Outcome'}
        '400': {$ref: '#/components/responses/Malformed'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '404': {$ref: '#/components/responses/NotFound'}
        '409': {$ref: '#/components/responses/Conflict'}
        '500': {$ref: '#/components/responses/Internal'}
        '503': {$ref: '#/components/responses/Unavailable'}
  /v1/sessions/{id}/questions:
    parameters:
      - $ref: '#/components/parameters/SessionId'
    get:
      operationId: getQuestions
      tags: [sessions]
      summary: Every candidate with the question and explanation it is asked with.
      description: The words `next_query` has when that candidate is asked, for front ends that show them all.
      responses:
        '200':
          description: The candidates in state order.
          content:
            application/json:
              schema:
                type: array
                items:
                  type: object
                  additionalProperties: false
                  required: [state, label, question, explanation]
                  properties:
                    state: {type: string}
                    label: {type: string}
                    question: {type: string}
                    explanation: {type: string}
        '400': {$ref: '#/components/responses/Malformed'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '404': {$ref: '#/components/responses/NotFound'}
        '409': {$ref: '#/components/responses/Conflict'}
        '500': {$ref: '#/components/responses/Internal'}
        '503': {$ref: '#/components/responses/Unavailable'}
  /v1/sessions/{id}/request:
    parameters:
      - $ref: '#/components/parameters/SessionId'
    get:
      operationId: getRequest
      tags: [sessions]
      summary: The request body as it was posted (the models and options).
      description: |
        Lets a client that did not create the session (the web page in
        another tab) draw its models. With `models=tabular`, each model
        posted in another tool's form (`gymnasium`, `drn`, `prism`) comes
        in the tabular form the service read it into (a human model without
        `states`: it has the robot's). The session's own key may read it
        only when its scenario sets `show_drawing`, and then gets the
        robot's model alone (`{"robot": …}`); otherwise it is the
        operator's.
      parameters:
        - name: models
          in: query
          required: false
          schema: {type: string, enum: [as_posted, tabular], default: as_posted}
      responses:
        '200':
          description: The request, or for the session's key the robot's model alone.
          content:
            application/json:
              schema:
                oneOf:
                  - {$ref: '#/components/schemas/SessionRequest'}
                  - {$ref: '#/components/schemas/DrawnTask'}
        '400': {$ref: '#/components/responses/Malformed'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '404': {$ref: '#/components/responses/NotFound'}
        '500': {$ref: '#/components/responses/Internal'}
        '503': {$ref: '#/components/responses/Unavailable'}
  /v1/sessions/{id}/events:
    parameters:
      - $ref: '#/components/parameters/SessionId'
    get:
      operationId: getEvents
      tags: [sessions]
      summary: The session's changes as Server-Sent Events.
      description: |
        On connect one event with the session's current state, then one per
        change: `progress` (data: the progress object, `null` while queued),
        `query` (data: the next query), `outcome` (data: the outcome),
        `failed` (data: `{"failure": ...}`), `expired` (data: `{}`; also for
        a session deleted while the stream is open). Each event's `id` is a
        number that grows; reconnecting with `Last-Event-ID` sends the
        current state again, numbered on from that id. The stream ends after
        `outcome`, `failed` or `expired`; a comment keeps it alive every 15
        seconds; the request timeout does not apply.
      parameters:
        - name: Last-Event-ID
          in: header
          required: false
          description: The id of the last event received.
          schema: {type: string}
      responses:
        '200':
          description: The event stream.
          content:
            text/event-stream:
              schema:
                description: One event; `data` is JSON.
                type: object
                required: [event, id, data]
                properties:
                  event: {type: string, enum: [progress, query, outcome, failed, expired]}
                  id: {type: string, pattern: '^[0-9]+$'}
                  data: {type: string}
        '400': {$ref: '#/components/responses/Malformed'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '404': {$ref: '#/components/responses/NotFound'}
        '500': {$ref: '#/components/responses/Internal'}
        '503': {$ref: '#/components/responses/Unavailable'}
  /v1/scenarios:
    post:
      operationId: createScenario
      tags: [scenarios]
      summary: Validate a task once, store it and compute it once, for many people.
      description: |
        Validated like a session request (a `422` at the field), plus the
        scenario's own fields. Computed once in the background by the same
        pipeline as a session, with a session's statuses, progress, waits,
        entity tags and events; then any number of sessions start from it
        (`POST /v1/sessions` with `{"scenario": id}`, or its join key).
        The answer carries its `join_key` and `join_path`. A scenario and
        its sessions are study data: `--session-ttl` never deletes them;
        only the operator's `DELETE` or its own `expires_at` does.
      parameters:
        - name: Idempotency-Key
          in: header
          required: false
          description: 1 to 255 visible ASCII characters; anything else is a 400.
          schema: {type: string, minLength: 1, maxLength: 255, pattern: '^[!-~]+$'}
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: '#/components/schemas/ScenarioRequest'}
      responses:
        '202':
          description: Stored and queued.
          headers:
            Location:
              description: The scenario's URL.
              schema: {type: string}
            Retry-After:
              description: Seconds to wait before polling again (always 1).
              schema: {type: string}
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Scenario'}
          links:
            GetScenario:
              operationId: getScenario
              parameters: {id: '$response.body#/id'}
        '400': {$ref: '#/components/responses/Malformed'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '413': {$ref: '#/components/responses/TooLarge'}
        '415': {$ref: '#/components/responses/UnsupportedMediaType'}
        '422': {$ref: '#/components/responses/Invalid'}
        '500': {$ref: '#/components/responses/Internal'}
        '503': {$ref: '#/components/responses/Unavailable'}
  /v1/scenarios/{id}:
    parameters:
      - $ref: '#/components/parameters/ScenarioId'
    get:
      operationId: getScenario
      tags: [scenarios]
      summary: The scenario, its current prior and the stats of its sessions.
      description: |
        With a wait, held while the scenario is queued or computing, or,
        with `If-None-Match`, until the body changes (a session of it
        starts or finishes, a new prior is fitted).
      parameters:
        - $ref: '#/components/parameters/Wait'
        - $ref: '#/components/parameters/Prefer'
        - name: If-None-Match
          in: header
          required: false
          description: An `ETag` of this scenario; while it is current the answer is a 304.
          schema: {type: string}
      responses:
        '200':
          description: The scenario.
          headers:
            ETag:
              description: Changes exactly when the scenario body changes.
              schema: {type: string}
            Preference-Applied: {$ref: '#/components/headers/PreferenceApplied'}
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Scenario'}
        '304':
          description: Not modified; `If-None-Match` names the current `ETag`.
          headers:
            ETag:
              description: The current tag.
              schema: {type: string}
            Preference-Applied: {$ref: '#/components/headers/PreferenceApplied'}
        '400': {$ref: '#/components/responses/Malformed'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '404': {$ref: '#/components/responses/NotFound'}
        '500': {$ref: '#/components/responses/Internal'}
        '503': {$ref: '#/components/responses/Unavailable'}
    delete:
      operationId: deleteScenario
      tags: [scenarios]
      summary: Delete the scenario, all its sessions and the versions of its prior.
      description: 'Deletes the scenario, every session of it with their answers and keys, and every version of its prior; a computation of it stops and stores nothing.'
      responses:
        '204':
          description: Deleted.
        '400': {$ref: '#/components/responses/Malformed'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '404': {$ref: '#/components/responses/NotFound'}
        '500': {$ref: '#/components/responses/Internal'}
        '503': {$ref: '#/components/responses/Unavailable'}
  /v1/scenarios/{id}/sessions:
    parameters:
      - $ref: '#/components/parameters/ScenarioId'
    get:
      operationId: getScenarioSessions
      tags: [scenarios]
      summary: The study data, the scenario's sessions, oldest first.
      description: |
        The finished and abandoned sessions (with `?status=all` also those
        in progress), as NDJSON (one `StudyRow` per line), or CSV with
        `Accept: text/csv` (columns `id`, `created_at`, `finished_at`,
        `prior_version`, `answers`, `questions`, `outcome_kind`,
        `subgoals`, `participant`, `attributes`, `condition`, `status`,
        `consented_at`, `completion_code`; lists and objects as JSON). With
        `?shape=answers`, one `StudyAnswerRow` per answer instead (CSV
        columns `session`, `participant`, `condition`, `position`, `state`,
        `label`, `answer`, `asked`, `asked_at`, `answered_at`,
        `response_ms`, `replaced_at`): the tidy form R and pandas read.
        `?participants=pseudonymised` replaces each participant id by the
        hex HMAC-SHA-256 of it under a secret the scenario keeps,
        `?participants=omit` leaves the field (and the CSV column) out. A
        full page carries `Link: <...>; rel="next"`, the URL of the next
        page with the same choices.
      parameters:
        - name: after
          in: query
          required: false
          description: The cursor of a page's `Link` (absent, the first page); anything else is a 400.
          schema: {type: string, pattern: '^[0-9]+$'}
        - name: limit
          in: query
          required: false
          description: Sessions per page, 1 to 1000 (the default); anything else is a 400.
          schema: {type: integer, minimum: 1, maximum: 1000, default: 1000}
        - name: status
          in: query
          required: false
          description: 'Absent: finished and abandoned sessions; `all`: every session, those in progress too; `finished`: finished ones only.'
          schema: {type: string, enum: [all, finished]}
        - name: participants
          in: query
          required: false
          description: 'Absent or `as_given`: participant ids as given; `pseudonymised`: as HMAC-SHA-256 under the scenario''s secret (hex); `omit`: left out.'
          schema: {type: string, enum: [as_given, pseudonymised, omit]}
        - name: shape
          in: query
          required: false
          description: 'Absent or `sessions`: a row per session; `answers`: a row per answer.'
          schema: {type: string, enum: [sessions, answers]}
      responses:
        '200':
          description: One page.
          headers:
            Link:
              description: The next page, when this one is full.
              schema: {type: string}
          content:
            application/x-ndjson:
              schema:
                oneOf:
                  - {$ref: '#/components/schemas/StudyRow'}
                  - {$ref: '#/components/schemas/StudyAnswerRow'}
            text/csv:
              schema: {type: string}
        '400': {$ref: '#/components/responses/Malformed'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '404': {$ref: '#/components/responses/NotFound'}
        '500': {$ref: '#/components/responses/Internal'}
        '503': {$ref: '#/components/responses/Unavailable'}
  /v1/scenarios/{id}/prior:
    parameters:
      - $ref: '#/components/parameters/ScenarioId'
    get:
      operationId: getScenarioPrior
      tags: [scenarios]
      summary: A version of the scenario's prior (by default the current one).
      description: 'The classes of a learned version, or version 0 (the declared prior) as one class; a version that does not exist is a `404`, a scenario still computing a `409`.'
      parameters:
        - name: version
          in: query
          required: false
          description: 0 (the declared prior), 1, ... (the fits); anything else is a 400, a version that does not exist a 404.
          schema: {type: integer, minimum: 0, maximum: 9223372036854775807}
        - name: condition
          in: query
          required: false
          description: The condition whose prior (each has its own versions); by default the scenario's first. A condition the scenario lacks is a 404.
          schema: {type: string, minLength: 1, maxLength: 64}
      responses:
        '200':
          description: The version.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Prior'}
        '409': {$ref: '#/components/responses/Conflict'}
        '400': {$ref: '#/components/responses/Malformed'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '404': {$ref: '#/components/responses/NotFound'}
        '500': {$ref: '#/components/responses/Internal'}
        '503': {$ref: '#/components/responses/Unavailable'}
  /v1/scenarios/{id}/request:
    parameters:
      - $ref: '#/components/parameters/ScenarioId'
    get:
      operationId: getScenarioRequest
      tags: [scenarios]
      summary: The scenario's models and options as posted, to draw them.
      description: 'The scenario''s request without its own fields, for a page to draw its models; with `?models=tabular`, imported models in the tabular form they were read into.'
      parameters:
        - name: models
          in: query
          required: false
          schema: {type: string, enum: [as_posted, tabular], default: as_posted}
      responses:
        '200':
          description: The models and options, as a session request.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/SessionRequest'}
        '400': {$ref: '#/components/responses/Malformed'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '404': {$ref: '#/components/responses/NotFound'}
        '500': {$ref: '#/components/responses/Internal'}
        '503': {$ref: '#/components/responses/Unavailable'}
  /v1/scenarios/{id}/events:
    parameters:
      - $ref: '#/components/parameters/ScenarioId'
    get:
      operationId: getScenarioEvents
      tags: [scenarios]
      summary: The scenario's changes as Server-Sent Events.
      description: |
        As a session's stream: `progress` while it computes, then
        `scenario` (data: the scenario body) once computed and on every
        change of its stats or prior, `failed` or `expired` (then the
        stream ends). Changes are coalesced: at most four `scenario`
        events a second, each the body after every change before it.
      parameters:
        - name: Last-Event-ID
          in: header
          required: false
          description: The id of the last event received.
          schema: {type: string}
      responses:
        '200':
          description: The event stream.
          content:
            text/event-stream:
              schema:
                description: One event; `data` is JSON.
                type: object
                required: [event, id, data]
                properties:
                  event: {type: string, enum: [progress, scenario, failed, expired]}
                  id: {type: string, pattern: '^[0-9]+$'}
                  data: {type: string}
        '400': {$ref: '#/components/responses/Malformed'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '404': {$ref: '#/components/responses/NotFound'}
        '500': {$ref: '#/components/responses/Internal'}
        '503': {$ref: '#/components/responses/Unavailable'}
  /v1/scenarios/{id}/join:
    parameters:
      - $ref: '#/components/parameters/ScenarioId'
    get:
      operationId: getJoinView
      tags: [scenarios]
      summary: What a participant sees of the scenario before joining it.
      description: |
        The scenario's name, status, intro and consent text, and whether it
        takes joins now; nothing of its people. Open to its join key and
        the operator.
      responses:
        '200':
          description: The join view.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/JoinView'}
        '400': {$ref: '#/components/responses/Malformed'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '404': {$ref: '#/components/responses/NotFound'}
        '500': {$ref: '#/components/responses/Internal'}
        '503': {$ref: '#/components/responses/Unavailable'}
  /v1/scenarios/{id}/close:
    parameters:
      - $ref: '#/components/parameters/ScenarioId'
    post:
      operationId: closeScenario
      tags: [scenarios]
      summary: Close the scenario to joins.
      description: |
        Joins committed after the close are a `409` of type
        `…:scenario-closed`; a participant who joined before still gets
        their session again. Its sessions keep their answers and take new
        ones. The answer is the scenario, with `closed_at`. The operator's.
      responses:
        '200':
          description: The scenario, closed.
          headers:
            ETag:
              description: The scenario body's tag.
              schema: {type: string}
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Scenario'}
        '400': {$ref: '#/components/responses/Malformed'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '404': {$ref: '#/components/responses/NotFound'}
        '500': {$ref: '#/components/responses/Internal'}
        '503': {$ref: '#/components/responses/Unavailable'}
  /v1/scenarios/{id}/join-key:
    parameters:
      - $ref: '#/components/parameters/ScenarioId'
    post:
      operationId: replaceJoinKey
      tags: [scenarios]
      summary: Replace the scenario's join key.
      description: |
        The old join key stops working at once (joins and the join view
        with it are a 401); the sessions' own keys stay valid. The answer is
        the scenario with its new `join_key` and `join_path`. The operator's.
      responses:
        '200':
          description: The scenario with its new join key.
          headers:
            ETag:
              description: The scenario body's tag.
              schema: {type: string}
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Scenario'}
        '400': {$ref: '#/components/responses/Malformed'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '404': {$ref: '#/components/responses/NotFound'}
        '500': {$ref: '#/components/responses/Internal'}
        '503': {$ref: '#/components/responses/Unavailable'}
  /healthz:
    get:
      operationId: healthz
      tags: [service]
      summary: Liveness.
      description: 'Answers while the process runs, whatever the database does.'
      responses:
        '200':
          description: The process answers.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Health'}
  /readyz:
    get:
      operationId: readyz
      tags: [service]
      summary: Readiness; checks the database.
      description: 'Answers `200` when the database answers, else `503`: what a load balancer asks before it sends requests.'
      responses:
        '200':
          description: The database answers.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Health'}
        '503': {$ref: '#/components/responses/Unavailable'}
  /metrics:
    get:
      operationId: metrics
      tags: [service]
      summary: The service's metrics, in Prometheus's text format (the operator's).
      description: 'Requests by method, route template (`unmatched` for a path no route matches) and status, with their durations; sessions and scenarios stored by status; computations running and the time of each phase; answers committed; group-commit batch sizes; planner cache hits and misses; refits; store errors. Behind the operator''s token when one is set; a join or session key is a `403`.'
      responses:
        '200':
          description: The metrics.
          content:
            text/plain:
              schema: {type: string}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '500': {$ref: '#/components/responses/Internal'}
        '503': {$ref: '#/components/responses/Unavailable'}
  /openapi.yaml:
    get:
      operationId: openapi
      tags: [service]
      summary: This document.
      description: 'This description of the API, as the service holds it.'
      responses:
        '200':
          description: The OpenAPI description.
          content:
            application/yaml:
              schema: {type: object}
  /:
    get:
      operationId: page
      tags: [page]
      summary: The web page for a person.
      description: Cacheable with its `ETag`; a Content-Security-Policy allows nothing from elsewhere.
      parameters:
        - name: If-None-Match
          in: header
          required: false
          schema: {type: string}
      responses:
        '200':
          description: The page.
          headers:
            ETag: {description: The page's tag., schema: {type: string}}
            Content-Security-Policy: {description: Only this origin., schema: {type: string}}
          content:
            text/html:
              schema: {type: string}
        '304':
          description: Not modified.
          headers:
            ETag: {description: The page's tag., schema: {type: string}}
  /assets/{name}:
    parameters:
      - name: name
        in: path
        required: true
        description: 'A script of the page (`app.js`, `api.js`, `draw.js`, `frame.js`, `files.js`, `scenario.js`, `participant.js`, `charts.js`, `words.js`, `dom.js`, `palette.js`, `grid.js`, `graph.js`, `state.js`, `form_errors.js`, `session_view.js`, `start.js`), `style.css` or `examples.json`.'
        schema: {type: string}
    get:
      operationId: asset
      tags: [page]
      summary: A script, style sheet or the bundled examples of the page.
      description: 'One of the page''s modules, its style sheet or the bundled examples, embedded in the binary; cacheable with its `ETag`.'
      parameters:
        - name: If-None-Match
          in: header
          required: false
          schema: {type: string}
      responses:
        '200':
          description: The asset.
          headers:
            ETag: {description: The asset's tag., schema: {type: string}}
          content:
            text/javascript:
              schema: {type: string}
            text/css:
              schema: {type: string}
            application/json:
              schema: {type: object}
        '304':
          description: Not modified.
          headers:
            ETag: {description: The asset's tag., schema: {type: string}}
        '404': {$ref: '#/components/responses/NotFound'}
components:
  securitySchemes:
    bearer:
      type: http
      scheme: bearer
      description: |
        One key per request (docs/api.md, Keys): the operator's token
        (`--api-token`: every route; without one the service listens on
        loopback only and a request without a key is the operator's), a
        scenario's join key (`GET /v1/scenarios/{id}/join` and joining it
        with `POST /v1/sessions`), or a session key (that session's `GET`,
        `/query`, `/questions`, `/policy`, `/events` and answers). `/healthz`,
        `/readyz`, `/openapi.yaml`, the page and its assets never need one.
  headers:
    PreferenceApplied:
      description: '`wait=S`, when the request asked with `Prefer: wait=S` (at most 25).'
      schema: {type: string}
  parameters:
    Wait:
      name: wait
      in: query
      required: false
      description: Seconds to hold the request while the session computes (0 to 25; more is a 400).
      schema: {type: number, minimum: 0, maximum: 25}
    Prefer:
      name: Prefer
      in: header
      required: false
      description: '`wait=S` (RFC 7240) means the same as `?wait=S`; a longer wait is cut to 25 s.'
      schema: {type: string}
    IfMatch:
      name: If-Match
      in: header
      required: false
      description: The session's `ETag` as last read; the change is made only if it is still that.
      schema: {type: string}
    SessionId:
      name: id
      in: path
      required: true
      description: A session id; anything outside 1 to 64 characters of [A-Za-z0-9_-] is a 400.
      schema: {type: string, pattern: '^[A-Za-z0-9_-]{1,64}$'}
    ScenarioId:
      name: id
      in: path
      required: true
      description: A scenario id; anything outside 1 to 64 characters of [A-Za-z0-9_-] is a 400.
      schema: {type: string, pattern: '^[A-Za-z0-9_-]{1,64}$'}
  responses:
    Malformed:
      description: The body is not JSON, or a parameter or header is malformed (the session id, `wait`, `models`, `Idempotency-Key`); `detail` names it, what it takes and what came.
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    Unauthorized:
      description: 'No key where the service has a token, or a key that opens nothing (not the token, not a current join key, not the key of a session that exists); `detail` says which keys open what.'
      headers:
        WWW-Authenticate:
          description: '`Bearer`'
          schema: {type: string}
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    TooManyJoins:
      description: More joins with a scenario's join key than its `joins_per_minute`; `Retry-After` says when to try again.
      headers:
        Retry-After:
          description: Seconds to wait.
          schema: {type: string}
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    Forbidden:
      description: 'A join key or session key used for what it does not open: `type` ends in `:forbidden` and `detail` says what the key is for.'
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    NotFound:
      description: No such session or route.
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    Stale:
      description: The session changed since the `ETag` that `If-Match` names.
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    Conflict:
      description: The session is not in a state that allows this.
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    TooLarge:
      description: The body exceeds the configured limit.
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    UnsupportedMediaType:
      description: The body is not declared as JSON.
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    Invalid:
      description: |
        The JSON has the wrong shape or fails validation; `errors` point at
        the fields. Beyond this document's schemas the service checks what a
        schema cannot say: ids must name states and be unique, outcome
        probabilities sum to 1 within 1e-6, a goal is reachable in every
        model, a human model agrees with the robot model on states, start
        and goals, a grid has one `S`, at least one `G` and rows of one
        length, and an answer must name a candidate. Numbers are JSON numbers: `10.0` is
        accepted wherever a number is, and there are no integer fields in a
        request.
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/ValidationProblem'}
    Internal:
      description: An internal error; details are in the service's log only.
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    Unavailable:
      description: The database does not answer for a moment, a budget was exceeded, the request timed out, or (creating a session) the service holds its maximum of sessions. `Retry-After` says when to retry.
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
  schemas:
    DrawnTask:
      description: What a participant's page draws of a scenario that shows the drawing.
      type: object
      additionalProperties: false
      required: [robot]
      properties:
        robot: {$ref: '#/components/schemas/Model'}
    SessionRequest:
      type: object
      additionalProperties: false
      required: [robot, humans]
      properties:
        robot: {$ref: '#/components/schemas/Model'}
        humans:
          type: array
          minItems: 1
          items: {$ref: '#/components/schemas/Model'}
        options:
          $ref: '#/components/schemas/Options'
    Model:
      description: |
        Tabular (`states`, `start`, `goals`, `transitions`; a human model may
        omit all but `transitions` and inherits the robot's), grid (`grid`
        alone), or the form another tool writes (docs/api.md, Models): `gymnasium` (a
        toy-text `P` table), `drn` (Storm's DRN file) or `prism` (PRISM's
        explicit files), with `goal_label` for the last two. A human model
        in a tool's form may lack some of the robot's states, never add
        one. A file that does not parse is a 422 pointing at the field, its
        message starting with `line N:`. A model has exactly one form.
      type: object
      additionalProperties: false
      oneOf:
        - title: TabularModel
          required: [transitions]
          properties: {grid: {not: {}}, gymnasium: {not: {}}, drn: {not: {}}, prism: {not: {}}, goal_label: {not: {}}}
        - title: GridModel
          required: [grid]
          properties: {states: {not: {}}, start: {not: {}}, goals: {not: {}}, transitions: {not: {}}, gymnasium: {not: {}}, drn: {not: {}}, prism: {not: {}}, goal_label: {not: {}}}
        - title: GymnasiumModel
          required: [gymnasium]
          properties: {states: {not: {}}, start: {not: {}}, goals: {not: {}}, transitions: {not: {}}, grid: {not: {}}, drn: {not: {}}, prism: {not: {}}, goal_label: {not: {}}}
        - title: DrnModel
          required: [drn]
          properties: {states: {not: {}}, start: {not: {}}, goals: {not: {}}, transitions: {not: {}}, grid: {not: {}}, gymnasium: {not: {}}, prism: {not: {}}}
        - title: PrismModel
          required: [prism]
          properties: {states: {not: {}}, start: {not: {}}, goals: {not: {}}, transitions: {not: {}}, grid: {not: {}}, gymnasium: {not: {}}, drn: {not: {}}}
      properties:
        states:
          type: array
          items: {$ref: '#/components/schemas/State'}
        start: {type: string}
        goals:
          type: array
          items: {type: string}
        transitions:
          type: array
          items: {$ref: '#/components/schemas/Transition'}
        grid:
          $ref: '#/components/schemas/Grid'
        gymnasium:
          $ref: '#/components/schemas/Gymnasium'
        drn:
          description: Storm's DRN export (`--exportbuild`, `stormpy.io.export_to_drn`), the whole file.
          type: string
        prism:
          $ref: '#/components/schemas/PrismExplicit'
        goal_label:
          description: The label of the goal states of a `drn` or `prism` model (default `goal`).
          type: string
        name:
          description: >-
            A name for a person ("walks over the bridge"); it changes nothing
            in the computation, and explanations list the names of human
            models.
          type: string
          minLength: 1
          maxLength: 128
    Gymnasium:
      description: |
        `env.unwrapped.P` of a gymnasium toy-text environment as `json.dumps`
        writes it: `P[state][action]` lists `[probability, next_state,
        reward, terminated]`. Goals default to the states entered by a
        terminating transition with reward > 0; transitions out of terminal
        states are ignored.
      type: object
      additionalProperties: false
      required: [P, start]
      properties:
        P:
          type: object
          additionalProperties:
            type: object
            additionalProperties:
              type: array
              items:
                type: array
                minItems: 4
                maxItems: 4
                items: {not: {}}
                prefixItems:
                  - {type: number}
                  - {type: integer, minimum: 0}
                  - {type: number}
                  - {type: boolean}
        start: {type: integer, minimum: 0}
        goals:
          type: array
          items: {type: integer, minimum: 0}
        states:
          description: Ids (or `{"id", "label"}` objects) in state order; default the decimal numbers.
          type: array
          items: {$ref: '#/components/schemas/State'}
    PrismExplicit:
      description: |
        PRISM's explicit export (`-exportmodel out.all`): `tra` in the MDP
        form (`states choices transitions`, then `s c t p [action]`) or the
        DTMC form (`states transitions`, then `s t p`), `lab` the labels
        (the start is the state labelled `init`), and optionally `sta`,
        whose valuations become the state ids.
      type: object
      additionalProperties: false
      required: [tra, lab]
      properties:
        tra: {type: string}
        lab: {type: string}
        sta: {type: string}
    State:
      oneOf:
        - {type: string, minLength: 1, maxLength: 128}
        - type: object
          additionalProperties: false
          required: [id]
          properties:
            id: {type: string, minLength: 1, maxLength: 128}
            label: {type: string}
            description: {type: string}
    Transition:
      type: object
      additionalProperties: false
      required: [from, action, outcomes]
      properties:
        from: {type: string}
        action: {type: string, minLength: 1}
        outcomes:
          description: Next state id to probability in (0, 1]; they sum to 1 within 1e-6.
          type: object
          minProperties: 1
          additionalProperties: {type: number, exclusiveMinimum: 0, maximum: 1}
    Grid:
      type: object
      additionalProperties: false
      required: [rows]
      properties:
        rows:
          type: array
          minItems: 1
          items: {type: string, minLength: 1, pattern: '^[.#SG~><^v]+$'}
        slip: {type: number, minimum: 0, maximum: 1}
        puddle_slip: {type: number, minimum: 0, maximum: 1}
    Options:
      type: object
      additionalProperties: false
      properties:
        achievement:
          type: string
          enum: [possible, almost_sure]
        discount: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
        strategy: {$ref: '#/components/schemas/Strategy'}
        prior: {$ref: '#/components/schemas/PriorOption'}
        priors: {$ref: '#/components/schemas/Priors'}
        cost: {$ref: '#/components/schemas/Cost'}
        costs: {$ref: '#/components/schemas/Costs'}
        not_sure_rate: {$ref: '#/components/schemas/NotSureRate'}
        question_price: {$ref: '#/components/schemas/QuestionPrice'}
    QuestionPrice:
      type: [number, 'null']
      minimum: 0
      description: >-
        The price of one unit of question cost in units of value (a policy's
        value is its expected discount at the goal, at most 1). With a price
        the strategy asks while a question is worth it, beyond the point where
        every possible subgoal can be honoured when a "no" would buy a better
        route; null (the default) stops there.
    NotSureRate:
      type: number
      minimum: 0
      exclusiveMaximum: 1
      description: The chance that a person answers "not sure" to a question, which the strategy plans for; default 0.
    Strategy:
      type: string
      enum: [optimal, query_all]
    PriorOption:
      oneOf:
        - {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
        - {type: string, const: frequency}
    Priors:
      type: object
      description: Per state id, a probability in (0, 1).
      additionalProperties: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
    Cost: {type: number, exclusiveMinimum: 0}
    Costs:
      type: object
      description: Per state id, a cost > 0.
      additionalProperties: {type: number, exclusiveMinimum: 0}
    ResolvedOptions:
      description: >-
        The three main options, resolved; prior, priors, cost, costs and
        not_sure_rate where the request gave them; question_price where it is
        set.
      type: object
      additionalProperties: false
      required: [achievement, discount, strategy]
      properties:
        achievement: {type: string, enum: [possible, almost_sure]}
        discount: {type: number}
        strategy: {type: string, enum: [optimal, query_all]}
        prior:
          oneOf:
            - {type: number}
            - {type: string, const: frequency}
        priors:
          type: object
          additionalProperties: {type: number}
        cost: {type: number}
        costs:
          type: object
          additionalProperties: {type: number}
        not_sure_rate: {type: number}
        question_price: {type: number, minimum: 0}
    ScenarioRequest:
      type: object
      additionalProperties: false
      required: [robot, humans]
      properties:
        robot: {$ref: '#/components/schemas/Model'}
        humans:
          type: array
          minItems: 1
          items: {$ref: '#/components/schemas/Model'}
        options:
          $ref: '#/components/schemas/Options'
        name: {type: string, minLength: 1, maxLength: 128}
        learn:
          description: Learn a prior from the answers of its finished sessions (off, no session's answers influence another's).
          type: boolean
          default: false
        refit_every:
          description: Newly finished sessions between two fits.
          type: integer
          minimum: 1
          maximum: 10000
          default: 10
        prior_strength:
          description: The weight `α` of the declared prior in a fit (its Beta prior's strength).
          type: number
          exclusiveMinimum: 0
          default: 2
        intro:
          description: What a participant reads first, on the join view and the participant's page.
          type: string
          minLength: 1
          maxLength: 4000
        consent:
          description: 'What a participant consents to; a join then needs `"consent": true`, and its time is recorded.'
          type: string
          minLength: 1
          maxLength: 4000
        abandon_after:
          description: Seconds without an answer after which a session of it is `abandoned` (kept as data, no more answers).
          type: integer
          minimum: 1
          maximum: 315360000
          default: 86400
        completion:
          description: 'Where a finished session sends its participant: a URL template taking `{participant}` and `{session}` (URL-encoded on substitution), a code, or both.'
          type: object
          additionalProperties: false
          minProperties: 1
          properties:
            url: {type: string, maxLength: 2000, pattern: '^[Hh][Tt][Tt][Pp][Ss]?://\S+$'}
            code: {type: string, minLength: 1, maxLength: 64}
        max_sessions:
          description: Most sessions it takes; joins past them are a `409` of type `…:scenario-full`.
          type: integer
          minimum: 1
          maximum: 1000000000
        closes_at:
          description: When it stops taking joins (a `409` of type `…:scenario-closed` after).
          type: string
          format: date-time
        joins_per_minute:
          description: Joins a minute with its join key, in each process; past them a `429` with `Retry-After`.
          type: integer
          minimum: 1
          maximum: 1000000
          default: 600
        expires_at:
          description: When it is deleted, with all its sessions; without it, it is kept until the operator deletes it.
          type: string
          format: date-time
        record_parameters:
          description: 'Names of the recruitment platform''s parameters that a join''s `parameters` keep in `attributes`, besides the ones always kept: `STUDY_ID`, `SESSION_ID`, `assignmentId`, `hitId`.'
          type: array
          maxItems: 12
          items: {type: string, minLength: 1, maxLength: 64}
        show_drawing:
          description: Whether the participant's page draws the task (the robot's model) beside each question; its sessions' keys may then read the robot's model at `GET /v1/sessions/{id}/request`.
          type: boolean
          default: false
        conditions:
          description: 'The conditions a study compares: each join is assigned one, in permuted blocks of as many joins as there are conditions. The analysis is shared; each condition plans under its own options (set over the scenario''s) and has its own versions of the prior. Without it the scenario has one condition, `default`.'
          type: array
          minItems: 2
          maxItems: 8
          items: {$ref: '#/components/schemas/Condition'}
        replace_abandoned:
          description: Whether the next join after a session is abandoned goes to that session's condition first (it takes no place in the blocks).
          type: boolean
          default: false
    Condition:
      type: object
      additionalProperties: false
      required: [name]
      properties:
        name:
          description: Unique in the scenario.
          type: string
          minLength: 1
          maxLength: 64
        options:
          description: The options it sets over the scenario's; the others are the scenario's, since the shared analysis depends on them.
          type: object
          additionalProperties: false
          properties:
            strategy: {$ref: '#/components/schemas/Strategy'}
            prior: {$ref: '#/components/schemas/PriorOption'}
            priors: {$ref: '#/components/schemas/Priors'}
            cost: {$ref: '#/components/schemas/Cost'}
            costs: {$ref: '#/components/schemas/Costs'}
        learn:
          description: Whether it learns its prior from the finished sessions of every condition; by default as the scenario's `learn`.
          type: boolean
    ScenarioCondition:
      type: object
      additionalProperties: false
      required: [name, learn, options, prior_version, expected_cost]
      properties:
        name: {type: string}
        learn: {type: boolean}
        options:
          description: The scenario's options with the condition's over them, once computed.
          oneOf:
            - {$ref: '#/components/schemas/ResolvedOptions'}
            - {type: 'null'}
        prior_version:
          description: The version of its prior a session joining now takes, once computed.
          type: [integer, 'null']
        expected_cost:
          description: Its expected costs under that version, once computed.
          oneOf:
            - {$ref: '#/components/schemas/ExpectedCost'}
            - {type: 'null'}
    ScenarioSessionRequest:
      type: object
      additionalProperties: false
      required: [scenario]
      properties:
        scenario: {type: string, pattern: '^[A-Za-z0-9_-]{1,64}$', description: A scenario's id.}
        name: {type: string, minLength: 1, maxLength: 128}
        participant:
          description: The participant's id (a recruitment platform's), unique in the scenario; joining again with it resumes the same session (`200`).
          type: string
          minLength: 1
          maxLength: 128
        attributes:
          description: What the recruitment platform passed on, by name (1 to 64 characters each).
          type: object
          maxProperties: 16
          propertyNames: {minLength: 1, maxLength: 64}
          additionalProperties: {type: string, minLength: 1, maxLength: 256}
        consent:
          description: That the participant agreed to the scenario's consent text; required (`true`) when it has one.
          type: boolean
        parameters:
          description: 'The recruitment platform''s parameters as the page found them in its address: the platform''s own (`STUDY_ID`, `SESSION_ID`, `assignmentId`, `hitId`) and the scenario''s `record_parameters` are kept in `attributes` (the join''s own `attributes` over them), the others dropped.'
          type: object
          maxProperties: 64
          propertyNames: {minLength: 1, maxLength: 64}
          additionalProperties: {type: string, minLength: 1, maxLength: 256}
    Scenario:
      type: object
      additionalProperties: false
      required: [id, name, status, progress, options, candidates, unachievable, maximal_sets,
                 expected_cost, learn, prior, stats, conditions, replace_abandoned, created_at,
                 expires_at, failure, warnings, join_key, join_path, closed_at]
      properties:
        id: {type: string}
        name: {type: [string, 'null']}
        status: {type: string, enum: [queued, computing, awaiting_answer, finished, failed]}
        progress:
          oneOf:
            - {$ref: '#/components/schemas/Progress'}
            - {type: 'null'}
        options: {$ref: '#/components/schemas/ResolvedOptions'}
        candidates:
          type: [array, 'null']
          items: {$ref: '#/components/schemas/Candidate'}
        unachievable:
          type: [array, 'null']
          items: {type: string}
        maximal_sets:
          type: [array, 'null']
          items: {$ref: '#/components/schemas/MaximalSet'}
        expected_cost:
          description: Under the current version of the prior of its first condition.
          oneOf:
            - {$ref: '#/components/schemas/ExpectedCost'}
            - {type: 'null'}
        learn: {type: boolean}
        prior:
          description: The current version of its first condition's prior, once computed.
          oneOf:
            - {$ref: '#/components/schemas/Prior'}
            - {type: 'null'}
        stats: {$ref: '#/components/schemas/ScenarioStats'}
        conditions:
          description: Its conditions in its order; one, `default`, unless it names them.
          type: array
          minItems: 1
          items: {$ref: '#/components/schemas/ScenarioCondition'}
        replace_abandoned: {type: boolean}
        created_at: {type: string, format: date-time}
        expires_at: {type: [string, 'null'], format: date-time}
        failure: {type: [string, 'null']}
        warnings:
          type: array
          items: {type: string}
        join_key:
          description: The key with which participants join it and see its join view; `null` for a scenario stored before scenarios had one (replace it to get one).
          type: [string, 'null']
        join_path:
          description: The page's address for participants, `/#/join/{id}/{join_key}`; a recruitment platform may append its parameters.
          type: [string, 'null']
        closed_at:
          description: When it closed to joins (`POST /v1/scenarios/{id}/close`, or its `closes_at` once passed).
          type: [string, 'null']
          format: date-time
    JoinView:
      type: object
      additionalProperties: false
      required: [id, name, status, intro, consent, accepting]
      properties:
        id: {type: string}
        name: {type: [string, 'null']}
        status: {type: string, enum: [queued, computing, awaiting_answer, finished, failed]}
        intro:
          description: What a participant reads first.
          type: [string, 'null']
        consent:
          description: 'What a participant consents to; when set, a join needs `"consent": true`.'
          type: [string, 'null']
        accepting:
          description: Whether a join would be taken now.
          type: boolean
    Prior:
      type: object
      additionalProperties: false
      required: [version, sessions_used, classes, log_likelihood, bic]
      properties:
        version: {type: integer, minimum: 0, description: 0 is the declared prior.}
        sessions_used: {type: integer, minimum: 0}
        classes:
          type: array
          minItems: 1
          items:
            type: object
            additionalProperties: false
            required: [weight, p]
            properties:
              weight: {type: number, minimum: 0, maximum: 1}
              p:
                description: Each candidate's probability of being wanted in this class, by id.
                type: object
                additionalProperties: {type: number, minimum: 0, maximum: 1}
        log_likelihood: {type: [number, 'null'], description: '`null` for version 0.'}
        bic: {type: [number, 'null'], description: '`null` for version 0.'}
    ScenarioStats:
      type: object
      additionalProperties: false
      required: [sessions, finished, questions, candidates, outcomes, conditions, comparison]
      properties:
        sessions: {type: integer, minimum: 0}
        finished: {type: integer, minimum: 0}
        questions:
          description: Questions asked (not volunteered answers) per finished session.
          type: object
          additionalProperties: false
          required: [mean, sd, counts]
          properties:
            mean: {type: [number, 'null']}
            sd: {type: [number, 'null'], description: Over the finished sessions (dividing by their number).}
            counts:
              description: Finished sessions by their number of questions.
              type: object
              additionalProperties: {type: integer, minimum: 1}
        candidates:
          type: array
          items:
            type: object
            additionalProperties: false
            required: [state, asked, confirmed, denied]
            properties:
              state: {type: string}
              asked: {type: integer, minimum: 0}
              confirmed: {type: integer, minimum: 0}
              denied: {type: integer, minimum: 0}
        outcomes:
          type: object
          additionalProperties: false
          required: [achievable, infeasible]
          properties:
            achievable: {type: integer, minimum: 0}
            infeasible: {type: integer, minimum: 0}
        conditions:
          description: >-
            Each condition's figures, in the scenario's order (one, `default`,
            in a scenario without conditions), from its finished sessions.
          type: array
          items: {$ref: '#/components/schemas/ConditionStats'}
        comparison:
          description: Each condition after the first against the first.
          type: array
          items: {$ref: '#/components/schemas/ConditionComparison'}
    ConditionStats:
      type: object
      additionalProperties: false
      required: [name, sessions, finished, abandoned, questions, response_ms, outcomes]
      properties:
        name: {type: string}
        sessions: {type: integer, minimum: 0}
        finished: {type: integer, minimum: 0}
        abandoned: {type: integer, minimum: 0}
        questions:
          description: >-
            Questions asked per finished session: the mean from one session,
            the standard deviation (dividing by n - 1) and the 95% interval of
            the mean (Student's t on n - 1 degrees of freedom) from two.
          type: object
          additionalProperties: false
          required: [mean, sd, ci95]
          properties:
            mean: {type: [number, 'null']}
            sd: {type: [number, 'null']}
            ci95: {$ref: '#/components/schemas/Interval'}
        response_ms:
          description: The median time to answer a question asked, as the clients measured it.
          type: object
          additionalProperties: false
          required: [median]
          properties:
            median: {type: [number, 'null'], minimum: 0}
        outcomes:
          type: object
          additionalProperties: false
          required: [achievable, infeasible]
          properties:
            achievable: {type: integer, minimum: 0}
            infeasible: {type: integer, minimum: 0}
    ConditionComparison:
      type: object
      additionalProperties: false
      required: [condition, against, difference, ci95, df]
      properties:
        condition: {type: string}
        against: {type: string, description: The first condition's name.}
        difference:
          type: [number, 'null']
          description: Its mean questions minus the first's (one finished session each on).
        ci95:
          description: Welch's 95% interval of the difference (two finished sessions each on).
          $ref: '#/components/schemas/Interval'
        df:
          type: [number, 'null']
          description: >-
            The Welch-Satterthwaite degrees of freedom (two finished sessions
            each on; `null` while neither condition's questions vary).
    Interval:
      description: '`[low, high]`, or `null` until there are enough sessions.'
      type: [array, 'null']
      items: {type: number}
      minItems: 2
      maxItems: 2
    StudyRow:
      type: object
      additionalProperties: false
      required: [id, created_at, finished_at, prior_version, answers, questions, outcome_kind,
                 subgoals, attributes, condition, status, consented_at, completion_code]
      properties:
        id: {type: string}
        created_at: {type: string, format: date-time}
        finished_at: {type: [string, 'null'], format: date-time}
        prior_version: {type: [integer, 'null'], minimum: 0}
        answers:
          type: array
          items:
            type: object
            additionalProperties: false
            required: [state, answered_at, asked, asked_at, response_ms, replaced_at]
            description: An answer as it was given, with `is_subgoal` or with `not_sure`.
            properties:
              state: {type: string}
              is_subgoal: {type: boolean}
              not_sure: {type: boolean, const: true}
              answered_at: {type: string, format: date-time}
              asked: {type: boolean, description: 'Asked (`true`) or volunteered.'}
              asked_at:
                description: When the question was shown (the session's start, or the answer before); `null` for a volunteered answer.
                type: [string, 'null']
                format: date-time
              response_ms:
                description: The person's time to answer, as their client measured and sent it.
                type: [integer, 'null']
                minimum: 0
              replaced_at:
                description: When a change replaced or withdrew it; `null` while it stands.
                type: [string, 'null']
                format: date-time
        questions: {type: integer, minimum: 0, description: The current answers that were asked.}
        outcome_kind: {type: [string, 'null'], enum: [achievable, infeasible, null]}
        subgoals:
          type: array
          items: {type: string}
        participant:
          description: The participant's id as given, or pseudonymised (`?participants=pseudonymised`); absent with `?participants=omit`; `null` for a join without one.
          type: [string, 'null']
        attributes:
          description: What the recruitment platform passed on.
          type: [object, 'null']
          additionalProperties: {type: string}
        condition: {type: string, description: The condition the session was assigned (`default` in a scenario without conditions).}
        status: {type: string, enum: [queued, computing, awaiting_answer, finished, failed, abandoned]}
        consented_at: {type: [string, 'null'], format: date-time}
        completion_code: {type: [string, 'null'], description: "The scenario's completion code, for a finished session."}
    StudyAnswerRow:
      type: object
      additionalProperties: false
      required: [session, condition, position, state, label, answer, asked, asked_at, answered_at,
                 response_ms, replaced_at]
      properties:
        session: {type: string}
        participant: {type: [string, 'null'], description: As in StudyRow.}
        condition: {type: string}
        position: {type: integer, minimum: 0, description: "The answer's place among the session's answers, from 0."}
        state: {type: string}
        label: {type: string}
        answer: {type: string, enum: ['yes', 'no', not_sure]}
        asked: {type: boolean}
        asked_at: {type: [string, 'null'], format: date-time}
        answered_at: {type: string, format: date-time}
        response_ms: {type: [integer, 'null'], minimum: 0}
        replaced_at: {type: [string, 'null'], format: date-time, description: When another answer replaced it; `null` while it stands.}
    AnswerChange:
      description: A sure answer or "not sure", for the candidate the path names.
      oneOf:
        - $ref: '#/components/schemas/SureChange'
        - $ref: '#/components/schemas/NotSureChange'
    SureChange:
      type: object
      additionalProperties: false
      required: [is_subgoal]
      properties:
        is_subgoal: {type: boolean, description: Whether the person wants the route to pass through it.}
        response_ms:
          description: The person's time from seeing the question to answering it, in milliseconds, as the client measured it; kept with the answer for the study data.
          type: integer
          minimum: 0
          maximum: 86400000
    NotSureChange:
      type: object
      additionalProperties: false
      required: [not_sure]
      properties:
        not_sure: {type: boolean, const: true, description: The person does not know; the candidate is not asked again.}
        response_ms:
          description: The person's time from seeing the question to answering it, in milliseconds, as the client measured it; kept with the answer for the study data.
          type: integer
          minimum: 0
          maximum: 86400000
    AnswerRequest:
      description: A sure answer (`is_subgoal`) or "not sure" (`not_sure`), exactly one of the two.
      oneOf:
        - $ref: '#/components/schemas/SureAnswerRequest'
        - $ref: '#/components/schemas/NotSureAnswerRequest'
    SureAnswerRequest:
      type: object
      additionalProperties: false
      required: [state, is_subgoal]
      properties:
        state: {type: string, description: A candidate's id.}
        is_subgoal: {type: boolean, description: Whether the person wants the route to pass through it.}
        response_ms:
          description: The person's time from seeing the question to answering it, in milliseconds, as the client measured it; kept with the answer for the study data.
          type: integer
          minimum: 0
          maximum: 86400000
    NotSureAnswerRequest:
      type: object
      additionalProperties: false
      required: [state, not_sure]
      properties:
        state: {type: string, description: A candidate's id.}
        not_sure: {type: boolean, const: true, description: The person does not know; the candidate is not asked again.}
        response_ms:
          description: The person's time from seeing the question to answering it, in milliseconds, as the client measured it; kept with the answer for the study data.
          type: integer
          minimum: 0
          maximum: 86400000
    Session:
      type: object
      additionalProperties: false
      required: [id, status, created_at, progress, options, candidates, unachievable,
                 maximal_sets, expected_cost, answers, next_query, outcome, failure, warnings,
                 expires_at, scenario, prior_version, condition, completion]
      properties:
        id: {type: string}
        status:
          description: '`abandoned`: a session of a scenario with no answer for its `abandon_after`; kept as study data, it takes no more answers.'
          type: string
          enum: [queued, computing, awaiting_answer, finished, failed, abandoned]
        created_at: {type: string, format: date-time}
        progress:
          oneOf:
            - {$ref: '#/components/schemas/Progress'}
            - {type: 'null'}
        options: {$ref: '#/components/schemas/ResolvedOptions'}
        candidates:
          type: [array, 'null']
          items: {$ref: '#/components/schemas/Candidate'}
        unachievable:
          type: [array, 'null']
          items: {type: string}
        maximal_sets:
          type: [array, 'null']
          items: {$ref: '#/components/schemas/MaximalSet'}
        expected_cost:
          oneOf:
            - {$ref: '#/components/schemas/ExpectedCost'}
            - {type: 'null'}
        answers:
          type: array
          items: {$ref: '#/components/schemas/Answer'}
        next_query:
          oneOf:
            - {$ref: '#/components/schemas/NextQuery'}
            - {type: 'null'}
        outcome:
          oneOf:
            - {$ref: '#/components/schemas/Outcome'}
            - {type: 'null'}
        failure: {type: [string, 'null']}
        warnings:
          type: array
          items: {type: string}
        expires_at:
          description: |
            When the session is deleted unless answered again (each answer
            moves it on by the service's session lifetime); `null`: never.
            An expired session is a 404.
          type: [string, 'null']
          format: date-time
        scenario:
          description: The scenario the session was started from; `null` for a session of its own models.
          type: [string, 'null']
        prior_version:
          description: The version of its condition's prior it asks under, from its start to its end.
          type: [integer, 'null']
          minimum: 0
        condition:
          description: The condition of its scenario it was assigned (`default` in a scenario without conditions); `null` for a session of no scenario.
          type: [string, 'null']
        completion:
          description: Where a finished session of a scenario with a `completion` sends its participant (the URL with `{participant}` and `{session}` put in); `null` before it finishes, or without one.
          oneOf:
            - type: object
              additionalProperties: false
              required: [url, code]
              properties:
                url: {type: [string, 'null']}
                code: {type: [string, 'null']}
            - {type: 'null'}
        show_drawing:
          description: '`true` in a session of a scenario whose participants see the drawing; absent otherwise.'
          type: boolean
          enum: [true]
        session_key:
          description: 'The key that opens this session alone (`Authorization: Bearer <key>`), only in the answer that creates or resumes the session.'
          type: string
    Progress:
      type: object
      additionalProperties: false
      required: [phase, done, total]
      properties:
        phase: {type: string, enum: [bottlenecks, achievability, strategy]}
        done: {type: integer, minimum: 0}
        total: {type: integer, minimum: 0}
    Candidate:
      type: object
      additionalProperties: false
      required: [state, label, bottleneck_in]
      properties:
        state: {type: string}
        label: {type: string, description: "The state's label, or its id where it has none."}
        bottleneck_in:
          type: array
          description: Indices of the human models in which it is a bottleneck.
          items: {type: integer, minimum: 0}
    MaximalSet:
      type: object
      additionalProperties: false
      required: [states, value, value_exact]
      properties:
        states:
          type: array
          items: {type: string}
        value: {type: number}
        value_exact:
          type: boolean
          description: >-
            False where the set's product model exceeds the product budget and
            the value is that of an ordered policy (exact for that policy, a
            lower bound of the optimal value).
    ExpectedCost:
      type: object
      additionalProperties: false
      required: [strategy, query_all, value]
      properties:
        strategy:
          type: number
          description: The expected cost of the questions the session's strategy asks.
        query_all:
          type: number
          description: The expected cost of asking about every candidate in turn.
        value:
          type: [number, 'null']
          description: >-
            The expected final value under the session's strategy: the final
            policy's value times its honour_probability, 0 where infeasible,
            averaged over the answers. With a question_price, value minus the
            price times strategy is the expected utility the strategy
            maximises. Null where the strategy's decision tree is too large to
            walk, and in sessions stored before it was reported.
    Answer:
      description: A current answer, in the form it was given.
      oneOf:
        - $ref: '#/components/schemas/SureAnswer'
        - $ref: '#/components/schemas/NotSureAnswer'
    SureAnswer:
      type: object
      additionalProperties: false
      required: [state, is_subgoal]
      properties:
        state: {type: string}
        is_subgoal: {type: boolean}
    NotSureAnswer:
      type: object
      additionalProperties: false
      required: [state, not_sure]
      properties:
        state: {type: string}
        not_sure: {type: boolean, const: true}
    NextQuery:
      type: object
      additionalProperties: false
      required: [state, label, bottleneck_in, expected_remaining_cost, asked_so_far, question, explanation]
      properties:
        state: {type: string}
        label: {type: string}
        bottleneck_in:
          type: array
          items: {type: integer, minimum: 0}
        expected_remaining_cost: {type: number}
        asked_so_far: {type: integer, minimum: 0}
        question:
          type: string
          description: 'The question to put to a person: `Do you want the route to pass through {label}?`'
        explanation:
          type: string
          description: >-
            Why it is asked: the named ways of seeing the task in which every
            route passes it, or in how many of the distinct ways it does.
    Rule:
      description: >-
        In `state`, with `visited` (the subgoals visited so far, exact
        policies) or `progress` (how many members of `order` were entered in
        order, ordered policies), take `action`.
      oneOf:
        - type: object
          additionalProperties: false
          required: [state, visited, action]
          properties:
            state: {type: string}
            visited:
              type: array
              items: {type: string}
            action: {type: string}
        - type: object
          additionalProperties: false
          required: [state, progress, action]
          properties:
            state: {type: string}
            progress: {type: integer, minimum: 0}
            action: {type: string}
    Policy:
      type: object
      additionalProperties: false
      required: [order, rules]
      properties:
        order:
          description: >-
            The visiting order of an ordered policy (the subgoals in the order
            it heads for them); null for the exact policy.
          oneOf:
            - type: array
              items: {type: string}
            - {type: 'null'}
        rules:
          type: array
          items: {$ref: '#/components/schemas/Rule'}
    Plan:
      type: object
      additionalProperties: false
      required: [subgoals, value, value_exact, reach_probability, expected_steps, route, policy]
      properties:
        subgoals:
          type: array
          items: {type: string}
        value: {type: number}
        value_exact: {type: boolean}
        reach_probability:
          type: number
          minimum: 0
          maximum: 1
          description: The probability that the policy enters the goal with every subgoal visited, on the policy's own Markov chain.
        expected_steps:
          type: [number, 'null']
          minimum: 0
          description: The expected number of steps to the goal given that the policy reaches it; null when it never does.
        route:
          type: array
          items: {$ref: '#/components/schemas/RouteStop'}
          description: The states of the policy's most probable path from the start to the goal (ties to the fewer steps, then the first in state order), in visiting order, each consecutive repeat once.
        policy: {$ref: '#/components/schemas/Policy'}
    RouteStop:
      type: object
      additionalProperties: false
      required: [state, label]
      properties:
        state: {type: string}
        label: {type: string}
    Outcome:
      oneOf:
        - type: object
          additionalProperties: false
          required: [kind, subgoals, value, value_exact, reach_probability, expected_steps, route,
                     left_out, honour_probability, policy]
          properties:
            kind: {type: string, const: achievable}
            subgoals:
              type: array
              items: {type: string}
            value: {type: number}
            value_exact: {type: boolean}
            reach_probability:
              type: number
              minimum: 0
              maximum: 1
              description: The probability that the policy enters the goal with every subgoal visited, on the policy's own Markov chain.
            expected_steps:
              type: [number, 'null']
              minimum: 0
              description: The expected number of steps to the goal given that the policy reaches it; null when it never does.
            route:
              type: array
              items: {$ref: '#/components/schemas/RouteStop'}
              description: The states of the policy's most probable path from the start to the goal (ties to the fewer steps, then the first in state order), in visiting order, each consecutive repeat once.
            left_out:
              type: array
              items: {type: string}
              description: The candidates answered "not sure" that the policy cannot honour with the rest, in state order; empty unless nothing was left to ask.
            honour_probability:
              type: number
              minimum: 0
              maximum: 1
              description: The chance that none of the left-out candidates is wanted (1 when none is left out).
            policy: {$ref: '#/components/schemas/Policy'}
        - type: object
          additionalProperties: false
          required: [kind, confirmed, unachievable_core, best_effort, left_out, honour_probability]
          properties:
            kind: {type: string, const: infeasible}
            confirmed:
              type: array
              items: {type: string}
            unachievable_core:
              type: array
              items: {type: string}
            best_effort:
              oneOf:
                - {$ref: '#/components/schemas/Plan'}
                - {type: 'null'}
            left_out:
              type: array
              maxItems: 0
              items: {type: string}
            honour_probability: {type: number, const: 0}
    Health:
      type: object
      additionalProperties: false
      required: [status]
      properties:
        status: {type: string}
    FieldError:
      type: object
      additionalProperties: false
      required: [pointer, message]
      properties:
        pointer: {type: string, description: RFC 6901 JSON pointer into the request body.}
        message: {type: string}
    Problem:
      type: object
      additionalProperties: false
      required: [type, title, status, detail]
      properties:
        type: {type: string}
        title: {type: string}
        status: {type: integer}
        detail: {type: string}
        errors:
          type: array
          items: {$ref: '#/components/schemas/FieldError'}
    ValidationProblem:
      allOf:
        - {$ref: '#/components/schemas/Problem'}
        - type: object
          required: [errors]
          properties:
            errors:
              type: array
              minItems: 1
              items: {$ref: '#/components/schemas/FieldError'}
