// A Foxglove client, built on Foxglove's own client library
// (@foxglove/ws-protocol over ws), that watches one of our Foxglove
// WebSocket servers: it subscribes to every channel advertised, the
// channel named by --last after all the others (our runs wait for a
// subscriber of /ga/generation, so that it sees every message), decodes
// every message with @foxglove/rosmsg2-serialization against the schema
// its channel advertised, and, once the server closes the connection,
// writes what it received as JSON lines to OUT: one line per channel
// ({"channel": topic, "schemaName", "encoding"}), then one per message in
// arrival order ({"topic", "time" (ns, as a string), "data" (hex),
// "decoded" (for /ga/generation only)}), then {"errors": [...],
// "status": [...], "parameters": N, "serverTime": ns}.
//
// Usage: node foxglove_watch.mjs URL OUT [--last TOPIC] [--play] [--pause-after N] [--count-only]
//   --count-only: decode every message but keep none (OUT gets the summary
//   line, with "received": N), as a viewer that only looks does;
//   --play: send a playback request "play" once subscribed (a replay started --paused);
//   --pause-after N: pause after N messages, wait a second, then play again.
import { writeFileSync } from "node:fs";
import WebSocket from "ws";
import wsProtocol from "@foxglove/ws-protocol";
import { parse } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";

const { FoxgloveClient } = wsProtocol;
const [url, out, ...rest] = process.argv.slice(2);
const flag = (name) => {
  const i = rest.indexOf(name);
  return i < 0 ? undefined : rest[i + 1] ?? true;
};
const last = flag("--last") ?? "/ga/generation";
const play = flag("--play") !== undefined;
const pauseAfter = flag("--pause-after") === undefined ? undefined : Number(flag("--pause-after"));
const countOnly = flag("--count-only") !== undefined;

// The SDK's server speaks the Foxglove WebSocket protocol under its current name.
const ws = new WebSocket(url, ["foxglove.sdk.v1"]);
const client = new FoxgloveClient({ ws });
const channels = new Map(); // channel id -> channel
const subscriptions = new Map(); // subscription id -> {channel, reader}
const lines = [];
const errors = [];
const status = [];
let parameters = 0;
let serverTime = "0";
let lastSubscribed = false;
let received = 0;

function subscribe(channel) {
  let reader = null;
  try {
    reader = new MessageReader(parse(channel.schema, { ros2: true }));
  } catch (e) {
    errors.push(`${channel.topic}: schema does not parse: ${e}`);
  }
  const id = client.subscribe(channel.id);
  subscriptions.set(id, { channel, reader });
}

function playback(command, requestId) {
  // opcode 3 (playbackControlRequest): command u8, speed f32, had_seek u8, seek_time u64, id length u32, id.
  const id = Buffer.from(requestId);
  const b = Buffer.alloc(1 + 1 + 4 + 1 + 8 + 4 + id.length);
  let o = b.writeUInt8(3, 0);
  o = b.writeUInt8(command === "play" ? 0 : 1, o);
  o = b.writeFloatLE(1.0, o);
  o = b.writeUInt8(0, o);
  o = b.writeBigUInt64LE(0n, o);
  o = b.writeUInt32LE(id.length, o);
  id.copy(b, o);
  ws.send(b);
}

// The server advertises its channels in several messages, in no set order,
// all before it answers a request: the answer to a getParameters sent at
// once marks the end of them. Then every channel is subscribed, the --last
// one after all the others; a channel advertised later, on arrival.
client.on("serverInfo", () => client.getParameters([], "fence"));
client.on("advertise", (advertised) => {
  for (const c of advertised) {
    channels.set(c.id, c);
    lines.push(JSON.stringify({ channel: c.topic, schemaName: c.schemaName, encoding: c.encoding }));
    if (countOnly) lines.pop();
    if (lastSubscribed) subscribe(c);
  }
});
client.on("parameterValues", ({ parameters: p, id }) => {
  parameters = p.length;
  if (id !== "fence" || lastSubscribed) return;
  const all = [...channels.values()];
  for (const c of all) if (c.topic !== last) subscribe(c);
  for (const c of all) if (c.topic === last) subscribe(c);
  lastSubscribed = true;
  if (play) playback("play", "start");
});

client.on("message", ({ subscriptionId, timestamp, data }) => {
  const sub = subscriptions.get(subscriptionId);
  if (!sub) {
    errors.push(`a message for unknown subscription ${subscriptionId}`);
    return;
  }
  const bytes = Buffer.from(data.buffer, data.byteOffset, data.byteLength);
  if (countOnly) {
    try {
      sub.reader?.readMessage(bytes);
    } catch (e) {
      if (errors.length < 20) errors.push(`${sub.channel.topic}: does not decode: ${e}`);
    }
    received += 1;
    return;
  }
  const line = { topic: sub.channel.topic, time: timestamp.toString(), data: bytes.toString("hex") };
  try {
    const value = sub.reader?.readMessage(bytes);
    if (sub.channel.topic === "/ga/generation") line.decoded = value;
  } catch (e) {
    if (errors.length < 20) errors.push(`${sub.channel.topic}: does not decode: ${e}`);
  }
  lines.push(JSON.stringify(line, (_, v) => (typeof v === "bigint" ? v.toString() : v)));
  received += 1;
  if (pauseAfter !== undefined && received === pauseAfter) {
    playback("pause", "pause");
    setTimeout(() => playback("play", "resume"), 1000);
  }
});

client.on("time", ({ timestamp }) => {
  serverTime = timestamp.toString();
});
client.on("status", (s) => status.push(s.message));
// playbackState (binary opcode 5) is newer than this client library, which says so and reads on.
client.on("error", (e) => {
  if (!`${e}`.includes("opcode in binary message: 5")) errors.push(`client: ${e}`);
});
client.on("close", () => {
  lines.push(JSON.stringify({ errors, status, parameters, serverTime, received }));
  writeFileSync(out, lines.join("\n") + "\n");
  process.exit(0);
});
