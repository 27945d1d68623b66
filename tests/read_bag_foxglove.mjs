// Reads a bag's MCAP file as Foxglove opens it (@mcap/core with the
// decompressors of @mcap/support, schemas parsed by @foxglove/rosmsg,
// messages decoded by @foxglove/rosmsg2-serialization) and prints, as JSON,
// how many messages of each topic decoded, and the first error if any.
// Usage: node read_bag_foxglove.mjs FILE.mcap   (run from a folder whose
// node_modules holds those packages; tests/bag.rs installs them).
import { readFileSync } from "node:fs";
import { McapStreamReader } from "@mcap/core";
import { loadDecompressHandlers } from "@mcap/support";
import { parse } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";

const file = process.argv[2];
const reader = new McapStreamReader({ decompressHandlers: await loadDecompressHandlers(), validateCrcs: true });
reader.append(readFileSync(file));
const schemas = new Map();
const channels = new Map();
const decoders = new Map();
const counts = {};
const errors = [];
for (let record; (record = reader.nextRecord()); ) {
  if (record.type === "Schema") {
    schemas.set(record.id, record);
  } else if (record.type === "Channel") {
    channels.set(record.id, record);
    const schema = schemas.get(record.schemaId);
    try {
      const text = new TextDecoder().decode(schema.data);
      decoders.set(record.id, new MessageReader(parse(text, { ros2: true })));
    } catch (e) {
      errors.push(`${record.topic}: schema ${schema.name}: ${e.message}`);
    }
  } else if (record.type === "Message") {
    const channel = channels.get(record.channelId);
    const decoder = decoders.get(record.channelId);
    if (!decoder) continue;
    try {
      decoder.readMessage(record.data);
      counts[channel.topic] = (counts[channel.topic] ?? 0) + 1;
    } catch (e) {
      if (errors.length < 5) errors.push(`${channel.topic}: ${e.message}`);
    }
  }
}
console.log(JSON.stringify({ counts, errors }));
