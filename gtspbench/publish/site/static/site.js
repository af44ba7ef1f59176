// gtspbench site: sortable and filterable tables on every page; the answer picker on the home
// page (its numbers are precomputed into the page's JSON: this script only looks them up).
"use strict";

function cellKey(td) {
  if (td.dataset.v !== undefined) return parseFloat(td.dataset.v);
  return td.textContent.trim().toLowerCase();
}

function compareKeys(a, b) {
  const an = typeof a === "number", bn = typeof b === "number";
  if (an && bn) return a - b;
  if (an) return -1; // numbers before text ("-" for missing sorts last)
  if (bn) return 1;
  return a < b ? -1 : a > b ? 1 : 0;
}

function sortTable(th) {
  const table = th.closest("table");
  const index = Array.prototype.indexOf.call(th.parentNode.children, th);
  const ascending = th.getAttribute("aria-sort") !== "ascending";
  table.querySelectorAll("thead th").forEach(h => h.removeAttribute("aria-sort"));
  th.setAttribute("aria-sort", ascending ? "ascending" : "descending");
  const body = table.tBodies[0];
  const rows = Array.from(body.rows);
  rows.sort((r1, r2) => {
    const c = compareKeys(cellKey(r1.cells[index]), cellKey(r2.cells[index]));
    return ascending ? c : -c;
  });
  rows.forEach(r => body.appendChild(r));
}

function filterTable(input) {
  const table = document.getElementById(input.dataset.table);
  const words = input.value.toLowerCase().split(/\s+/).filter(w => w);
  Array.from(table.tBodies[0].rows).forEach(r => {
    const text = r.textContent.toLowerCase();
    r.hidden = !words.every(w => text.includes(w));
  });
}

document.addEventListener("click", e => {
  const th = e.target.closest("table.sortable thead th");
  if (th) sortTable(th);
});
document.addEventListener("input", e => {
  if (e.target.matches("input.filter")) filterTable(e.target);
});

// ---- the home page -------------------------------------------------------------------------

function fmt(x, digits) {
  return x === null || x === undefined ? "-" : x.toFixed(digits);
}

function text(tag, content, cls) {
  const el = document.createElement(tag);
  el.textContent = content;
  if (cls) el.className = cls;
  return el;
}

function nearestFamily(data, n, m) {
  // nearest generated family by vertex count (log scale), then by cluster count
  let best = null, bestKey = null;
  data.families.forEach(f => {
    if (f.name === "gtsplib") return;
    const key = [Math.abs(Math.log(f.n / n)), m ? Math.abs(Math.log(f.m / m)) : 0];
    if (bestKey === null || key[0] < bestKey[0] - 1e-12 ||
        (Math.abs(key[0] - bestKey[0]) <= 1e-12 && key[1] < bestKey[1] - 1e-12)) {
      best = f; bestKey = key;
    }
  });
  return best;
}

function answerLine(family, cell) {
  const best = cell.best;
  if (!best.length) return `No solver has a tour on all ${cell.instances} instances under this budget.`;
  const row = cell.rows.find(r => r.solver === best[0]);
  const who = best.length > 1 ? `${best.join(", ")} (tied)` : best[0];
  return `Best on ${family.name} with ${cell.text}: ${who}, mean gap ${fmt(row.gap, 3)}% ` +
    `(${fmt(row.low, 3)} to ${fmt(row.high, 3)}) over the ${cell.instances} instances every solver here ran.`;
}

function renderRows(cell) {
  const body = document.querySelector("#answer-table tbody");
  body.replaceChildren();
  cell.rows.forEach(r => {
    const tr = document.createElement("tr");
    if (cell.best.includes(r.solver)) tr.className = "best";
    const name = r.solver + (r.stale ? " †" : "") + (r.partial ? " (other instances)" : "");
    tr.appendChild(text("td", name));
    [[r.gap, 3], [r.low, 3], [r.high, 3], [r.obj, 4], [r.wall_s, 3]].forEach(([v, d]) => {
      const td = text("td", fmt(v, d), "num");
      if (v !== null) td.dataset.v = v;
      tr.appendChild(td);
    });
    const solved = text("td", `${r.solved}/${r.instances}`, "num");
    solved.dataset.v = r.solved / Math.max(r.instances, 1);
    tr.appendChild(solved);
    body.appendChild(tr);
  });
}

function chartTraces(family, cell) {
  const bySolver = {};
  family.budgets.forEach(c => {
    if (c.seconds === null) return;
    c.rows.forEach(r => {
      if (r.gap === null || r.partial) return;
      (bySolver[r.solver] = bySolver[r.solver] || []).push({x: c.seconds, r: r, budget: c.budget});
    });
  });
  const traces = Object.keys(bySolver).sort().map(s => {
    const pts = bySolver[s].sort((a, b) => a.x - b.x);
    return {
      name: s, type: "scatter", mode: pts.length > 1 ? "lines+markers" : "markers",
      x: pts.map(p => p.x), y: pts.map(p => p.r.gap),
      text: pts.map(p => p.budget),
      error_y: {type: "data", symmetric: false, thickness: 1, width: 2,
                array: pts.map(p => p.r.high === null ? 0 : p.r.high - p.r.gap),
                arrayminus: pts.map(p => p.r.low === null ? 0 : p.r.gap - p.r.low)},
      hovertemplate: "%{fullData.name} [%{text}]: %{y:.3f}%<extra></extra>",
    };
  });
  if (family.mmfl && family.mmfl.gap !== null) {
    const o = family.mmfl;
    traces.push({name: "MMFL, ours (mean time per instance)", type: "scatter", mode: "markers",
      x: [o.seconds], y: [o.gap], marker: {symbol: "star", size: 14, color: "#c0392b"},
      error_y: {type: "data", symmetric: false, array: [o.high === null ? 0 : o.high - o.gap],
                arrayminus: [o.low === null ? 0 : o.gap - o.low]}});
  }
  if (family.paper_mmfl) {
    const p = family.paper_mmfl;
    traces.push({name: "MMFL, the paper's, different draws (its own gap definition)", type: "scatter",
      mode: "markers", x: [p.seconds], y: [p.gap],
      marker: {symbol: "diamond-open", size: 13, color: "#8e44ad", line: {width: 2}}});
  }
  return traces;
}

function renderChart(family, cell) {
  const el = document.getElementById("chart");
  if (typeof Plotly === "undefined") { el.textContent = "Plotly did not load."; return; }
  const shapes = cell.seconds === null ? [] : [{type: "line", xref: "x", yref: "paper", x0: cell.seconds,
    x1: cell.seconds, y0: 0, y1: 1, line: {dash: "dot", color: "#555"}}];
  Plotly.react(el, chartTraces(family, cell), {
    title: {text: `${family.name}: mean gap against the time per instance`},
    xaxis: {type: "log", title: {text: "seconds per instance (limit; MMFL: measured)"}},
    yaxis: {title: {text: "mean gap to the reference, %"}, rangemode: "tozero"},
    shapes: shapes, margin: {t: 50, r: 20}, legend: {orientation: "h", y: -0.25},
  }, {displaylogo: false, responsive: true});
}

function renderPoints(family) {
  const el = document.getElementById("mmfl-points");
  el.replaceChildren();
  const o = family.mmfl, p = family.paper_mmfl;
  el.appendChild(text("li", o ? `MMFL, ours: mean gap ${fmt(o.gap, 3)}% (${fmt(o.low, 3)} to ` +
    `${fmt(o.high, 3)}) on ${o.instances} instances, ${fmt(o.seconds, 3)} s per instance (no time limit).`
    : "MMFL, ours: no run on this family."));
  el.appendChild(text("li", p ? `MMFL, the paper's, different draws: Obj ${fmt(p.obj, 2)}, Gap ` +
    `${fmt(p.gap, 2)}% (to the best mean of its own table, not to our reference), ` +
    `${fmt(p.seconds, 4)} s per instance on the paper's hardware.`
    : "MMFL, the paper's: the paper has no cell for this family."));
}

function setupAnswer() {
  const source = document.getElementById("answers");
  if (!source) return;
  const data = JSON.parse(source.textContent);
  const famSel = document.getElementById("family"), budSel = document.getElementById("budget");
  data.families.forEach((f, i) => famSel.appendChild(new Option(
    f.name === "gtsplib" ? `gtsplib (${f.instances} files)` : `${f.name} (n=${f.n}, m=${f.m})`, i)));
  function family() { return data.families[parseInt(famSel.value, 10)]; }
  function fillBudgets(keep) {
    const f = family();
    budSel.replaceChildren();
    f.budgets.forEach((c, i) => budSel.appendChild(new Option(c.text, i)));
    const same = f.budgets.findIndex(c => c.budget === keep);
    const bench = f.budgets.findIndex(c => c.budget.startsWith("tpc="));
    budSel.value = String(same >= 0 ? same : bench >= 0 ? bench : 0);
  }
  function show() {
    const f = family(), c = f.budgets[parseInt(budSel.value, 10)];
    document.getElementById("answer-line").textContent = answerLine(f, c);
    renderRows(c);
    renderPoints(f);
    renderChart(f, c);
  }
  famSel.addEventListener("change", () => {
    const cur = family().budgets[parseInt(budSel.value, 10)];
    fillBudgets(cur ? cur.budget : null); show();
  });
  budSel.addEventListener("change", show);
  document.getElementById("nearest").addEventListener("submit", e => {
    e.preventDefault();
    const n = parseFloat(document.getElementById("my-n").value);
    const m = parseFloat(document.getElementById("my-m").value);
    const note = document.getElementById("nearest-note");
    if (!(n > 0)) { note.textContent = "Give a vertex count above 0."; return; }
    const f = nearestFamily(data, n, m > 0 ? m : null);
    famSel.value = String(data.families.indexOf(f));
    note.textContent = `Nearest family: ${f.name} (n=${f.n}, m=${f.m}).`;
    famSel.dispatchEvent(new Event("change"));
  });
  const start = data.families.findIndex(f => f.name === "n100-m20");
  famSel.value = String(start >= 0 ? start : 0);
  fillBudgets(null);
  show();
}

// ---- the claims page: the paper's Obj against ours, coloured by verdict ------------------------

function setupClaims() {
  const source = document.getElementById("claims-data");
  if (!source || typeof Plotly === "undefined") return;
  const cells = JSON.parse(source.textContent).filter(c => c.paper !== null && c.ours !== null);
  const colours = {"consistent": "#1e7b34", "equivalent": "#1e7b34", "differs": "#c0392b",
                   "inconclusive": "#d68910"};
  const verdicts = Array.from(new Set(cells.map(c => c.verdict))).sort();
  const traces = verdicts.map(v => {
    const mine = cells.filter(c => c.verdict === v);
    return {name: v, type: "scatter", mode: "markers", x: mine.map(c => c.paper), y: mine.map(c => c.ours),
      text: mine.map(c => `${c.table}, ${c.family}, ${c.algorithm}`),
      marker: {color: colours[v] || "#777", size: 7},
      error_y: {type: "data", symmetric: false, thickness: 1, width: 0,
                array: mine.map(c => c.high === null ? 0 : c.high - c.ours),
                arrayminus: mine.map(c => c.low === null ? 0 : c.ours - c.low)},
      hovertemplate: "%{text}<br>paper %{x:.2f}, ours %{y:.3f}<extra></extra>"};
  });
  const all = cells.map(c => c.paper).concat(cells.map(c => c.ours));
  const lo = Math.min.apply(null, all), hi = Math.max.apply(null, all);
  traces.push({name: "paper = ours", type: "scatter", mode: "lines", x: [lo, hi], y: [lo, hi],
    line: {dash: "dot", color: "#888"}, hoverinfo: "skip"});
  Plotly.react(document.getElementById("claims-chart"), traces, {
    xaxis: {type: "log", title: {text: "the paper's mean Obj"}},
    yaxis: {type: "log", title: {text: "our mean Obj (95% interval)"}},
    margin: {t: 20, r: 20}, legend: {orientation: "h", y: -0.2}}, {displaylogo: false, responsive: true});
}

document.addEventListener("DOMContentLoaded", setupAnswer);
document.addEventListener("DOMContentLoaded", setupClaims);
