// Sortable tables: click a header; cells sort by their leading number when they have one.
function cellKey(text) {
  const number = parseFloat(text.replace("−", "-"));
  return Number.isNaN(number) ? text.toLowerCase() : number;
}
document.querySelectorAll("table.sortable").forEach((table) => {
  table.querySelectorAll("th").forEach((th, column) => {
    th.addEventListener("click", () => {
      const up = !th.classList.contains("sorted-up");
      table.querySelectorAll("th").forEach((h) => h.classList.remove("sorted-up", "sorted-down"));
      th.classList.add(up ? "sorted-up" : "sorted-down");
      const body = table.tBodies[0];
      const rows = Array.from(body.rows);
      rows.sort((a, b) => {
        const x = cellKey(a.cells[column].textContent), y = cellKey(b.cells[column].textContent);
        const order = typeof x === typeof y ? (x < y ? -1 : x > y ? 1 : 0) : (typeof x === "number" ? -1 : 1);
        return up ? order : -order;
      });
      rows.forEach((row) => body.appendChild(row));
    });
  });
});

// The case browser: pick a gap run and a case; see each world's outcome and the case's media.
const caseData = document.getElementById("case-data");
if (caseData) {
  const runs = JSON.parse(caseData.textContent);
  const runPick = document.getElementById("case-run"), casePick = document.getElementById("case-pick");
  const differs = document.getElementById("case-differs"), view = document.getElementById("case-view");
  const worldNames = { holonomic: "holonomic", mujoco: "MuJoCo" };
  runs.forEach((run, i) => runPick.add(new Option(`${run.label}, ${run.humans} humans (${run.id})`, i)));

  function element(tag, attributes = {}, text = "") {
    const node = document.createElement(tag);
    Object.entries(attributes).forEach(([key, value]) => node.setAttribute(key, value));
    if (text) node.textContent = text;
    return node;
  }

  function outcomeTable(entry) {
    const table = element("table");
    const head = table.createTHead().insertRow();
    ["world", "outcome", "time (s)", "closest gap (m)", "path (m)", "contact"].forEach((h) => head.appendChild(element("th", {}, h)));
    const body = table.createTBody();
    Object.entries(entry.worlds).forEach(([world, e]) => {
      const row = body.insertRow();
      row.insertCell().textContent = worldNames[world] || world;
      const outcome = row.insertCell();
      outcome.textContent = e.outcome;
      outcome.className = `outcome-${e.outcome}`;
      [e.time, e.min_gap, e.path].forEach((v) => { row.insertCell().textContent = v === null ? "-" : v; });
      row.insertCell().textContent = e.contact ? "yes" : "no";
    });
    return table;
  }

  function startMap(entry, radius) {
    // The humans' start positions (episodes.jsonl), metres, y up.
    const ns = "http://www.w3.org/2000/svg", half = radius + 1.5, size = 220;
    const svg = document.createElementNS(ns, "svg");
    svg.setAttribute("viewBox", `${-half} ${-half} ${2 * half} ${2 * half}`);
    svg.setAttribute("width", size); svg.setAttribute("height", size);
    svg.setAttribute("role", "img"); svg.setAttribute("aria-label", "humans' start positions");
    const ring = document.createElementNS(ns, "circle");
    Object.entries({ cx: 0, cy: 0, r: radius, fill: "none", stroke: "#bbb", "stroke-width": 0.04 }).forEach(([k, v]) => ring.setAttribute(k, v));
    svg.appendChild(ring);
    entry.humans.forEach(([x, y], i) => {
      const dot = document.createElementNS(ns, "circle");
      Object.entries({ cx: x, cy: -y, r: 0.3, fill: "#ef6c00", "fill-opacity": 0.7 }).forEach(([k, v]) => dot.setAttribute(k, v));
      const label = document.createElementNS(ns, "text");
      Object.entries({ x: x, y: -y + 0.12, "font-size": 0.35, "text-anchor": "middle", fill: "#fff" }).forEach(([k, v]) => label.setAttribute(k, v));
      label.textContent = i;
      svg.append(dot, label);
    });
    const figure = element("figure");
    figure.append(svg, element("figcaption", {}, "humans' start positions (m)"));
    return figure;
  }

  function outcomesDiffer(entry) {
    return new Set(Object.values(entry.worlds).map((e) => e.outcome)).size > 1;
  }

  function fillCases() {
    const run = runs[runPick.value];
    casePick.innerHTML = "";
    run.cases.forEach((entry, i) => {
      if (differs.checked && !outcomesDiffer(entry)) return;
      const outcomes = Object.values(entry.worlds).map((e) => e.outcome).join(" / ");
      casePick.add(new Option(`case ${entry.case} (seed ${entry.seed}): ${outcomes}`, i));
    });
    showCase();
  }

  function showCase() {
    view.innerHTML = "";
    const run = runs[runPick.value];
    if (casePick.value === "") { view.textContent = "No case to show."; return; }
    const entry = run.cases[casePick.value];
    view.append(outcomeTable(entry), startMap(entry, run.radius));
    entry.media.forEach((path) => {
      const figure = element("figure");
      figure.append(path.endsWith(".mp4") ? element("video", { src: encodeURI(path), controls: "", muted: "", preload: "metadata" })
                                          : element("img", { src: encodeURI(path), alt: path }),
                    element("figcaption", {}, path));
      view.appendChild(figure);
    });
  }

  runPick.addEventListener("change", fillCases);
  casePick.addEventListener("change", showCase);
  differs.addEventListener("change", fillCases);
  fillCases();
}
