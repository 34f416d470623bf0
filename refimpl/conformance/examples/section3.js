#!/usr/bin/env node
// A conformance adapter for §III of the paper (Eqs. (5)-(12)), in JavaScript on Node, written from
// docs/conformance.md and the vector files' headers alone, as an implementer outside refimpl would.
// It speaks the stdio protocol: one hello line, then one JSON answer line per JSON request line.
//
//   refimpl conformance --command "node section3.js" --require num_subenvironments,...
//
// Ties in the ASRP argmax go to the lowest index; r = eta and e = len(q) are accepted.
"use strict";

const readline = require("readline");

class Rejection extends Error {
  constructor(type, message) {
    super(message);
    this.type = type;
  }
}

const typeError = (message) => new Rejection("TypeError", message);
const valueError = (message) => new Rejection("ValueError", message);

// An integer is a number whose value is integral, whatever its spelling (3, 3.0 and 3e0 alike: A-140).
function integer(name, value) {
  if (typeof value !== "number" || !Number.isInteger(value)) {
    throw typeError(`${name}=${JSON.stringify(value)}: must be an integer`);
  }
  return value;
}

function atLeast(name, value, minimum) {
  if (integer(name, value) < minimum) {
    throw valueError(`${name}=${value}: must be >= ${minimum}`);
  }
  return value;
}

// Eq. (5): eta = ceil(dim(S_env) / delta_S).
function numSubenvironments({ dim_s_env, delta_s }) {
  atLeast("dim_s_env", dim_s_env, 1);
  atLeast("delta_s", delta_s, 1);
  return Math.ceil(dim_s_env / delta_s);
}

// §III-A: consecutive blocks of delta_S states, the last one possibly shorter.
function partitionStates({ dim_s_env, delta_s }) {
  const eta = numSubenvironments({ dim_s_env, delta_s });
  const blocks = [];
  for (let w = 0; w < eta; w++) {
    const block = [];
    for (let s = w * delta_s; s < Math.min((w + 1) * delta_s, dim_s_env); s++) block.push(s);
    blocks.push(block);
  }
  return blocks;
}

// Eqs. (6)-(7): the argmax over the first e action values (the lowest index on a tie).
function asrpAction({ q, e }) {
  if (!Array.isArray(q)) throw typeError("q: must be an array of real numbers");
  if (q.some(Array.isArray)) throw valueError("q: must be 1-dimensional");
  if (!q.every((x) => typeof x === "number")) throw typeError("q: must be an array of real numbers");
  if (q.length === 0) throw valueError("q: must hold at least one action value");
  atLeast("e", e, 1);
  if (e > q.length) throw valueError(`e=${e}: must be <= len(q) = ${q.length}`);
  let best = 0;
  for (let a = 1; a < e; a++) if (q[a] > q[best]) best = a;
  return best;
}

function team(r, eta) {
  integer("r", r);
  atLeast("eta", eta, 1);
  atLeast("r", r, 1);
  if (r < eta) throw valueError(`r=${r}: must be >= eta = ${eta}`);
}

// Eq. (8): agent i works in sub-environment i mod eta, so N_w counts the i with i mod eta = w.
function agentCounts({ r, eta }) {
  team(r, eta);
  return Array.from({ length: eta }, (_, w) => Math.floor(r / eta) + (w < r % eta ? 1 : 0));
}

// Eq. (9): D[i][w] = 1 when agent i works in sub-environment w.
function distributionMatrix({ r, eta }) {
  team(r, eta);
  return Array.from({ length: r }, (_, i) => Array.from({ length: eta }, (_, w) => (i % eta === w ? 1 : 0)));
}

function matrix(name, D) {
  if (!Array.isArray(D)) throw typeError(`${name}: must be a 2-D array of 0/1`);
  if (D.length === 0 || !D.every(Array.isArray) || D[0].length === 0) {
    throw valueError(`${name}: must be 2-D with at least one column`);
  }
  if (!D.every((row) => row.length === D[0].length)) throw valueError(`${name}: rows must have one length`);
  if (!D.every((row) => row.every((x) => typeof x === "number"))) {
    throw typeError(`${name}: must be a 2-D array of 0/1`);
  }
  if (!D.every((row) => row.every((x) => x === 0 || x === 1))) throw valueError(`${name}: entries must be 0 or 1`);
  D.forEach((row, i) => {
    if (row.reduce((a, b) => a + b, 0) > 1) throw valueError(`${name}: row ${i} has more than one 1`);
  });
  return D;
}

// Eq. (10): N_w is the sum of column w of D.
function countsFromMatrix({ D }) {
  matrix("D", D);
  return D[0].map((_, w) => D.reduce((sum, row) => sum + row[w], 0));
}

// Eq. (11): the rows of the agents that ended become 0.
function recordEnd({ D, ended }) {
  matrix("D", D);
  const r = D.length;
  let mask;
  if (typeof ended === "boolean") throw typeError("ended: must be an agent index, not a bool");
  if (typeof ended === "number") {
    integer("ended", ended);
    if (ended < 0) throw valueError(`ended=${ended}: must be >= 0`);
    if (ended >= r) throw valueError(`ended=${ended}: must be an agent index < r = ${r}`);
    mask = D.map((_, i) => i === ended);
  } else if (Array.isArray(ended) && ended.every((x) => typeof x === "boolean")) {
    if (ended.length !== r) throw valueError(`ended: a mask must have shape (${r},)`);
    mask = ended;
  } else {
    throw typeError("ended: must be a boolean mask or an int");
  }
  return D.map((row, i) => (mask[i] ? row.map(() => 0) : row.slice()));
}

function counts(name, value) {
  if (!Array.isArray(value)) throw typeError(`${name}: must be a list of integers`);
  if (value.length === 0 || value.some(Array.isArray)) throw valueError(`${name}: must be 1-D and non-empty`);
  if (!value.every((x) => typeof x === "number" && Number.isInteger(x))) {
    throw typeError(`${name}: must hold integers`);
  }
  if (value.some((x) => x < 0)) throw valueError(`${name}: entries must be >= 0`);
  return value;
}

// Eq. (12) under the reading named: 'equation' some N_w < l; 'example' l agents of one w
// ended; 'half' some N_w < N_w(0) / 2.
function missionComplete({ counts: N, l, reading, initial_counts: N0 }) {
  const readings = ["equation", "example", "half"];
  if (!readings.includes(reading)) throw valueError(`reading=${JSON.stringify(reading)}: must be one of ${readings}`);
  counts("counts", N);
  atLeast("l", l, 1);
  if (N0 === null || N0 === undefined) {
    if (reading !== "equation") throw valueError(`initial_counts: is required by reading '${reading}'`);
  } else {
    counts("initial_counts", N0);
    if (N0.length !== N.length) throw valueError("initial_counts: must have the shape of counts");
    if (N.some((n, w) => n > N0[w])) throw valueError("counts: must be <= initial_counts elementwise");
  }
  if (reading === "equation") return N.some((n) => n < l);
  if (reading === "example") return N.some((n, w) => N0[w] - n >= l);
  return N.some((n, w) => n < N0[w] / 2);
}

const FUNCTIONS = {
  num_subenvironments: numSubenvironments,
  partition_states: partitionStates,
  asrp_action: asrpAction,
  agent_counts: agentCounts,
  distribution_matrix: distributionMatrix,
  counts_from_matrix: countsFromMatrix,
  record_end: recordEnd,
  mission_complete: missionComplete,
};

function answer(request) {
  const implementation = FUNCTIONS[request.function];
  if (!implementation) return { skip: `no ${request.function} here` };
  try {
    return { output: implementation(request.inputs) };
  } catch (error) {
    if (error instanceof Rejection) return { error: { type: error.type, message: error.message } };
    return { error: { type: "InternalError", message: String(error) } };
  }
}

process.stdout.write(
  JSON.stringify({ protocol: "refimpl-conformance-stdio/1", functions: Object.keys(FUNCTIONS) }) + "\n"
);
readline.createInterface({ input: process.stdin }).on("line", (line) => {
  process.stdout.write(JSON.stringify(answer(JSON.parse(line))) + "\n");
});
