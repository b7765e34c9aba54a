// A Foxglove WebSocket client against `nullspace serve --foxglove`, built on @foxglove/ws-protocol
// as Foxglove and Lichtblick are: run by tests/foxglove_live.rs, which says what it checks.
//
//   node client.mjs live    --ws ws://HOST:PORT --api http://HOST:PORT/api/v1 --session ID --obstacle OID
//   node client.mjs handshake --ws ws://HOST:PORT --subprotocols A,B --expect 400|SUBPROTOCOL
//
// `live`: offers the subprotocols current Lichtblick offers (foxglove.websocket.v1 and
// foxglove.sdk.v1; Foxglove offers foxglove.sdk.v1), expects foxglove.sdk.v1; receives the
// session's five channels; subscribes; steps the lockstep session over REST and checks one message
// of every channel against the frame REST answers; publishes a bad pose (a status comes back) and
// a good one, and reads it back in the session's next frame over REST and on /tf; creates a
// second session over REST and sees its channels appear, deletes it and sees them go.
// `handshake`: offering the given subprotocols, the server must answer HTTP 400, or open the
// connection with the subprotocol expected.
// Prints one line per check; exits 1 on the first failure (or after 60 s without progress).

import { createRequire } from "node:module";
import wsProtocol from "@foxglove/ws-protocol";
import WebSocket from "ws";

const require = createRequire(import.meta.url);
const protobuf = require("protobufjs");
const descriptor = require("protobufjs/ext/descriptor"); // also adds Root.fromDescriptor

const { FoxgloveClient } = wsProtocol;

function args() {
  const [mode, ...rest] = process.argv.slice(2);
  const opts = { mode };
  for (let i = 0; i < rest.length; i += 2) opts[rest[i].replace(/^--/, "")] = rest[i + 1];
  return opts;
}

function fail(message) {
  console.error(`FAILED: ${message}`);
  process.exit(1);
}

function ok(message) {
  console.log(`ok: ${message}`);
}

function check(cond, message) {
  if (!cond) fail(message);
}

const watchdog = setTimeout(() => fail("no result within 60 s"), 60_000);

/** Resolves with the first value of `probe()` that is not undefined, polling every 20 ms. */
async function until(what, probe) {
  for (;;) {
    const v = await probe();
    if (v !== undefined) return v;
    await new Promise((r) => setTimeout(r, 20));
    if (until.failed) fail(what);
  }
}

async function rest(opts, method, path, body) {
  const r = await fetch(`${opts.api}${path}`, {
    method,
    headers: body === undefined ? {} : { "content-type": "application/json" },
    body: body === undefined ? undefined : JSON.stringify(body),
  });
  const text = await r.text();
  return { status: r.status, body: text ? JSON.parse(text) : null };
}

const near = (a, b) => Math.abs(a - b) <= 1e-9 * Math.max(1, Math.abs(a), Math.abs(b));
const nearAll = (a, b) => a.length === b.length && a.every((x, i) => near(x, b[i]));

function decoderFor(channel) {
  if (channel.encoding === "json") {
    const schema = JSON.parse(channel.schema);
    check(channel.schemaEncoding === "jsonschema", `${channel.topic}: schema encoding ${channel.schemaEncoding}`);
    check(schema.title === channel.schemaName, `${channel.topic}: schema title ${schema.title}`);
    const text = new TextDecoder();
    return (data) => JSON.parse(text.decode(data));
  }
  check(channel.encoding === "protobuf", `${channel.topic}: encoding ${channel.encoding}`);
  const bytes = Buffer.from(channel.schema, "base64");
  const root = protobuf.Root.fromDescriptor(descriptor.FileDescriptorSet.decode(bytes));
  const type = root.lookupType(channel.schemaName);
  return (data) =>
    type.toObject(type.decode(new Uint8Array(data.buffer, data.byteOffset, data.byteLength)), {
      longs: Number,
      defaults: true,
    });
}

async function handshake(opts) {
  const protocols = opts.subprotocols.split(",");
  const answer = await new Promise((resolve) => {
    const ws = new WebSocket(opts.ws, protocols);
    ws.on("unexpected-response", (_req, res) => resolve(String(res.statusCode)));
    ws.on("open", () => {
      resolve(ws.protocol);
      ws.close();
    });
    ws.on("error", (e) => resolve(`error ${e.message}`));
  });
  const expected = opts.expect === "400" ? "HTTP 400" : `open with ${opts.expect}`;
  const got = answer.startsWith("error ") ? answer : /^\d+$/.test(answer) ? `HTTP ${answer}` : `open with ${answer}`;
  check(got === expected, `offering ${protocols.join(", ")}: expected ${expected}, got ${got}`);
  ok(`offering ${protocols.join(", ")}: ${got}`);
}

async function live(opts) {
  const id = opts.session;
  const oid = opts.obstacle;
  const prefix = `/sessions/${id}/`;
  const names = ["joint_states", "tf", "ee_pose", "target_pose", "safety"];
  // What Lichtblick (since its foxglove.sdk.v1 support) offers; Foxglove offers foxglove.sdk.v1.
  const ws = new WebSocket(opts.ws, [FoxgloveClient.SUPPORTED_SUBPROTOCOL, "foxglove.sdk.v1"]);
  const client = new FoxgloveClient({ ws });
  const channels = new Map(); // id → channel
  const messages = new Map(); // topic → [decoded]
  const decoders = new Map(); // subscription id → [topic, decode]
  const statuses = [];
  const removed = new Set();
  let serverInfo;
  client.on("error", (e) => fail(`client error: ${e?.message ?? e}`));
  client.on("close", (e) => {
    if (!live.closing) fail(`connection closed: ${e.code} ${e.reason}`);
  });
  client.on("serverInfo", (info) => (serverInfo = info));
  client.on("status", (s) => statuses.push(s));
  client.on("advertise", (list) => list.forEach((c) => channels.set(c.id, c)));
  client.on("unadvertise", (ids) => ids.forEach((i) => removed.add(i)));
  client.on("message", ({ subscriptionId, data }) => {
    const [topic, decode] = decoders.get(subscriptionId) ?? [];
    if (!topic) return;
    if (!messages.has(topic)) messages.set(topic, []);
    messages.get(topic).push(decode(data));
  });

  await until("no serverInfo", () => serverInfo);
  check(ws.protocol === "foxglove.sdk.v1", `negotiated ${ws.protocol}`);
  ok(`connected with ${ws.protocol}; server "${serverInfo.name}"`);
  check(serverInfo.capabilities.includes("clientPublish"), `capabilities ${serverInfo.capabilities}`);
  check((serverInfo.supportedEncodings ?? []).includes("json"), `encodings ${serverInfo.supportedEncodings}`);
  ok("clientPublish with json");

  const byTopic = (topic) => [...channels.values()].find((c) => c.topic === topic && !removed.has(c.id));
  const mine = await until("the session's channels were not advertised", () => {
    const found = names.map((n) => byTopic(prefix + n));
    return found.every(Boolean) ? found : undefined;
  });
  const schemas = Object.fromEntries(mine.map((c) => [c.topic.slice(prefix.length), `${c.encoding} ${c.schemaName}`]));
  check(schemas.joint_states === "json nullspace.JointState", `joint_states: ${schemas.joint_states}`);
  check(schemas.tf === "protobuf foxglove.FrameTransforms", `tf: ${schemas.tf}`);
  check(schemas.ee_pose === "protobuf foxglove.PoseInFrame", `ee_pose: ${schemas.ee_pose}`);
  check(schemas.target_pose === "protobuf foxglove.PoseInFrame", `target_pose: ${schemas.target_pose}`);
  check(schemas.safety === "json nullspace.Safety", `safety: ${schemas.safety}`);
  ok(`advertised: ${names.map((n) => `${prefix}${n} (${schemas[n]})`).join(", ")}`);

  // Frames flow only while someone subscribes: the bridge counts as the session's subscriber then.
  const subscribers = async () => (await rest(opts, "GET", `/sessions/${id}`)).body.subscribers;
  check((await subscribers()) === 0, "a subscriber before subscribing");
  for (const c of mine) decoders.set(client.subscribe(c.id), [c.topic, decoderFor(c)]);
  await until("subscribing did not make the bridge a subscriber", async () => ((await subscribers()) === 1 ? true : undefined));
  ok("subscribed: the session counts one subscriber (the bridge), none before");

  // Step the lockstep session: the frame REST answers must reach every channel.
  const step = await rest(opts, "POST", `/sessions/${id}/step`, { steps: 1 });
  check(step.status === 200, `step: ${step.status} ${JSON.stringify(step.body)}`);
  const frame = step.body.frame;
  const latest = (name, match) => (messages.get(prefix + name) ?? []).find(match);
  const js = await until("no joint_states of the stepped frame", () =>
    latest("joint_states", (m) => nearAll(m.position, frame.q)),
  );
  check(JSON.stringify(js.name) === JSON.stringify(["joint1", "joint2", "joint3", "joint4", "joint5", "joint6", "joint7"]), `names ${js.name}`);
  check(js.position.length === 7 && js.velocity.length === 7, "7 positions and velocities");
  check(nearAll(js.velocity, frame.qdot), `velocity ${js.velocity} vs ${frame.qdot}`);
  check(js.header.frame_id === `${id}/base`, `frame_id ${js.header.frame_id}`);
  check(near(js.header.stamp.sec + js.header.stamp.nsec * 1e-9, frame.t), `stamp vs t ${frame.t}`);
  ok(`joint_states: ${js.name.join(" ")}, 7 positions = the frame's q at t = ${frame.t}`);

  const vec = (v) => [v.x, v.y, v.z];
  const tf = await until("no tf of the stepped frame", () =>
    latest("tf", (m) => m.transforms.some((t) => t.childFrameId === `${id}/ee` && nearAll(vec(t.translation), frame.ee.position))),
  );
  const child = (m, name) => m.transforms.find((t) => t.childFrameId === `${id}/${name}`);
  check(tf.transforms.every((t) => t.parentFrameId === `${id}/base`), "every transform from {id}/base");
  check(nearAll(vec(child(tf, "target").translation), frame.target.position), "tf target = frame.target");
  check(nearAll(vec(child(tf, `obstacle/${oid}`).translation), frame.obstacles[oid].position), "tf obstacle = frame.obstacles");
  const q = frame.ee.orientation.quaternion;
  const r = child(tf, "ee").rotation;
  check(nearAll([r.x, r.y, r.z, r.w], [q.x, q.y, q.z, q.w]), `ee rotation ${JSON.stringify(r)} vs ${JSON.stringify(q)}`);
  ok(`tf: ${tf.transforms.map((t) => t.childFrameId.slice(id.length + 1)).join(", ")} in ${id}/base, = the frame's poses`);

  for (const [name, pose] of [["ee_pose", frame.ee], ["target_pose", frame.target]]) {
    const m = await until(`no ${name} of the stepped frame`, () =>
      latest(name, (m) => nearAll(vec(m.pose.position), pose.position)),
    );
    check(m.frameId === `${id}/base`, `${name} frame ${m.frameId}`);
    ok(`${name}: PoseInFrame in ${m.frameId} at [${pose.position.map((x) => x.toFixed(3))}]`);
  }

  const safety = await until("no safety of the stepped frame", () => latest("safety", (m) => m.step === frame.step));
  check(near(safety.d_hat[oid], frame.d_hat[oid]) && near(safety.clearance[oid], frame.clearance[oid]), "d̂ and clearance");
  check(near(safety.k, frame.k) && safety.alarm === frame.alarm, "k and alarm");
  check(safety.safety.state === frame.safety.state, `state ${safety.safety.state}`);
  ok(`safety: d̂ ${safety.d_hat[oid].toFixed(3)}, clearance ${safety.clearance[oid].toFixed(3)} m, k ${safety.k}, ${safety.safety.state}`);

  // Client publish: a bad pose is answered with a status, a good one moves the obstacle.
  const topic = `${prefix}obstacles/${oid}/pose`;
  const pub = client.advertise({ topic, encoding: "json", schemaName: "nullspace.ObstaclePose" });
  const send = (msg) => client.sendMessage(pub, new TextEncoder().encode(JSON.stringify(msg)));
  send({ position: [1, 2] });
  const bad = await until("no status for a bad pose", () => statuses.find((s) => s.message.includes("position")));
  check(bad.level === 2, `status level ${bad.level}`);
  ok(`a bad pose is answered: "${bad.message}"`);
  send({ position: [0, 4.1, 2.6], orientation: { x: 0, y: 0, z: 0.7071067811865476, w: 0.7071067811865476 } });
  const obstacleNow = async () => {
    const s = await rest(opts, "GET", `/sessions/${id}`);
    return s.body.scenario.obstacles.find((o) => o.id === oid).pose;
  };
  const sent = [0.2, 3.9, 2.5];
  send({ position: { x: sent[0], y: sent[1], z: sent[2] } }); // foxglove.Pose's form
  await until("the published pose was not applied", async () => (nearAll((await obstacleNow()).position, sent) ? true : undefined));
  const next = await rest(opts, "POST", `/sessions/${id}/step`, { steps: 1 });
  check(next.status === 200, `step: ${next.status}`);
  const session = await rest(opts, "GET", `/sessions/${id}`);
  check(nearAll(session.body.frame.obstacles[oid].position, sent), `frame obstacle ${session.body.frame.obstacles[oid].position}`);
  ok(`published [${sent}] → GET /sessions/${id}: frame.obstacles.${oid} at step ${session.body.frame.step} = [${session.body.frame.obstacles[oid].position}]`);
  await until("the published pose is not on tf", () =>
    latest("tf", (m) => nearAll(vec(child(m, `obstacle/${oid}`).translation), sent)),
  );
  ok("and on tf");

  // Sessions come and go with their channels.
  const scenario = session.body.scenario;
  const made = await rest(opts, "POST", "/sessions", { scenario: { ...scenario, name: "second" }, mode: "lockstep" });
  check(made.status === 201, `create: ${made.status}`);
  const other = `/sessions/${made.body.id}/`;
  const theirs = await until("a new session's channels were not advertised", () => {
    const found = names.map((n) => byTopic(other + n));
    return found.every(Boolean) ? found : undefined;
  });
  ok(`a new session's channels appear (${other}…)`);
  const del = await rest(opts, "DELETE", `/sessions/${made.body.id}`);
  check(del.status === 204, `delete: ${del.status}`);
  await until("a deleted session's channels were not unadvertised", () =>
    theirs.every((c) => removed.has(c.id)) ? true : undefined,
  );
  check(mine.every((c) => !removed.has(c.id)), "the first session's channels stay");
  ok("and go when it is deleted");

  live.closing = true;
  client.close();
}

const opts = args();
setTimeout(() => (until.failed = true), 55_000);
if (opts.mode === "handshake") await handshake(opts);
else if (opts.mode === "live") await live(opts);
else fail(`unknown mode ${opts.mode}`);
clearTimeout(watchdog);
process.exit(0);
