// Reads a uavcov recording the way Foxglove does: @mcap/core's indexed reader (summary,
// chunk indexes, CRCs checked), zstd through @foxglove/wasm-zstd, each omgidl schema parsed
// by @foxglove/omgidl-parser and every CDR message decoded by
// @foxglove/omgidl-serialization's MessageReader; JSON channels parsed. Prints one JSON
// object: per channel its schema, encoding and count; the metadata; every world state's
// episode, tick and positions; every episode's T; the first scene update's entity ids.
// Used by tests/test_record.cpp: node tests/mcap_reader/read.mjs FILE.mcap
import { open } from "node:fs/promises";
import { McapIndexedReader } from "@mcap/core";
import { parseIDL } from "@foxglove/omgidl-parser";
import { MessageReader } from "@foxglove/omgidl-serialization";
import * as zstd from "@foxglove/wasm-zstd";

const file = process.argv[2];
if (!file) {
  console.error("usage: node read.mjs FILE.mcap");
  process.exit(2);
}
await zstd.isLoaded;
const handle = await open(file, "r");
const readable = {
  size: async () => BigInt((await handle.stat()).size),
  read: async (offset, size) => {
    const buf = Buffer.alloc(Number(size));
    await handle.read(buf, 0, Number(size), Number(offset));
    return buf;
  },
};
const reader = await McapIndexedReader.Initialize({
  readable,
  decompressHandlers: { zstd: (data, size) => zstd.decompress(data, Number(size)) },
});

const decoders = new Map();
const channels = {};
for (const [id, ch] of reader.channelsById) {
  const schema = reader.schemasById.get(ch.schemaId);
  channels[ch.topic] = { schema: schema?.name ?? "", schema_encoding: schema?.encoding ?? "", encoding: ch.messageEncoding, count: 0 };
  if (ch.messageEncoding === "cdr") {
    if (schema?.encoding !== "omgidl") throw new Error(`${ch.topic}: schema encoding ${schema?.encoding}, expected omgidl`);
    const text = new TextDecoder().decode(schema.data);
    decoders.set(id, new MessageReader(schema.name, parseIDL(text)));
  } else if (ch.messageEncoding === "json") {
    decoders.set(id, { readMessage: (data) => JSON.parse(new TextDecoder().decode(data)) });
  } else {
    throw new Error(`${ch.topic}: message encoding ${ch.messageEncoding}`);
  }
}

const metadata = {};
for await (const m of reader.readMetadata({ name: "uavcov" })) Object.assign(metadata, Object.fromEntries(m.metadata));

const worldStates = [];
const episodes = [];
const sceneEntities = new Set();
let decoded = 0;
let logLines = [];
for await (const msg of reader.readMessages({ validateCrcs: true })) {
  const ch = reader.channelsById.get(msg.channelId);
  const value = decoders.get(msg.channelId).readMessage(msg.data);
  channels[ch.topic].count++;
  decoded++;
  if (ch.topic === "uavcov_world_state") {
    for (const st of value.states) worldStates.push([st.header.episode, st.header.tick, Array.from(st.positions)]);
  } else if (ch.topic === "uavcov_episode_report") {
    episodes.push({ episode: value.header.episode, T: value.T, ticks: value.ticks });
  } else if (ch.topic === "/scene") {
    for (const e of value.entities) sceneEntities.add(e.id);
  } else if (ch.topic === "/log") {
    logLines.push(value.message);
  }
}
await handle.close();
console.log(
  JSON.stringify({
    library: reader.header.library,
    profile: reader.header.profile,
    chunks: reader.chunkIndexes.length,
    compression: [...new Set(reader.chunkIndexes.map((c) => c.compression))],
    channels,
    metadata,
    decoded,
    world_states: worldStates,
    episodes,
    scene_entities: [...sceneEntities].sort(),
    log: logLines,
  }),
);
