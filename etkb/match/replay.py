"""The match as a page a person can watch (paper: Figure 5, "simulation visualizations").

:func:`write_replay` writes one self-contained HTML file: the half field with its
place homes, the agents and the ball, each object's place home and the membership
shading of the selected object, the decision of every robot of ours with its
explanation, a timeline slider, play/pause and step buttons. The match log is
embedded in the page as JSON and drawn by a small inline script on a canvas; the
page loads nothing from the network.

Keys: space plays or pauses, the arrow keys step one tick, Home/End jump; a list
of buttons jumps to every end of an attack and every knowledge-base miss.
"""

from __future__ import annotations

import html
import json
from pathlib import Path
from typing import Any

from ..files import atomic_write

__all__ = ["write_replay", "replay_html"]

_CSS = """
*{box-sizing:border-box}
body{margin:0;font:14px/1.4 system-ui,-apple-system,Segoe UI,Roboto,sans-serif;color:#1b1b1b;
background:#f4f4f1}
header{padding:10px 16px;background:#1d3b2a;color:#fff}
header h1{font-size:18px;margin:0 0 2px}header p{margin:0;opacity:.85}
main{display:flex;gap:16px;padding:12px 16px;align-items:flex-start;flex-wrap:wrap}
#pitch{border-radius:4px;box-shadow:0 1px 4px #0004}
aside{flex:1;min-width:320px;max-width:560px}
.controls{display:flex;gap:6px;align-items:center;margin:8px 0}
.controls input[type=range]{flex:1}
button{font:inherit;padding:3px 10px;border:1px solid #888;border-radius:3px;background:#fff;
cursor:pointer}
.card{background:#fff;border:1px solid #ccc;border-radius:4px;padding:8px 10px;margin:8px 0}
.card h2{font-size:14px;margin:0 0 4px}
pre{white-space:pre-wrap;margin:4px 0 0;font:12px/1.35 ui-monospace,Menlo,Consolas,monospace;
background:#f7f7f7;padding:6px;border-radius:3px}
.kb-hit{color:#1a6b2a}.kb-miss{color:#a33}
.events{min-height:1.4em;color:#6b3d00}
table{border-collapse:collapse}td{padding:0 8px 0 0}
.mark{font-size:12px;padding:1px 6px;margin:2px}.mark.goal{background:#e4f5e0}
.legend span{display:inline-block;width:10px;height:10px;border-radius:50%;margin:0 4px 0 10px}
"""

_JS = r"""
(function(){
const LOG = JSON.parse(document.getElementById('match-log').textContent);
const H = LOG.header, T = LOG.ticks, P = H.config.pitch;
const cv = document.getElementById('pitch'), cx = cv.getContext('2d');
const M = 24, S = Math.min((cv.width - 2*M) / P.width, (cv.height - 2*M) / P.length);
// The goal line is at the top, as in the paper's numbering of the homes (home 1 top left).
const X = y => M + (y + P.width/2) * S, Y = x => M + (P.length - x) * S;
const GW = P.grid[0], GH = P.grid[1], CW = P.width / GW, CL = P.length / GH;
const slider = document.getElementById('t'), playBtn = document.getElementById('play');
const shadeSel = document.getElementById('shade');
const N = H.roster.length;
H.roster.forEach((a, i) => shadeSel.add(new Option(a.name, i)));
shadeSel.add(new Option('ball', N)); shadeSel.value = String(N);
slider.max = T.length - 1;
const colour = a => a.team === 'us' ? '#1f5fd1' : (a.role === 'keeper' ? '#f29d12' : '#d0312d');
function cellRect(h){ const r = Math.floor((h-1)/GW), c = (h-1)%GW;
  return [X(-P.width/2 + c*CW), Y(P.length - r*CL), CW*S, CL*S]; }
function centre(h){ const p = H.centres[h-1]; return [X(p[1]), Y(p[0])]; }
function lines(){
  cx.fillStyle = '#2f7d3b'; cx.fillRect(0, 0, cv.width, cv.height);
  for (let c = 0; c < GW; c++) for (let r = 0; r < GH; r++) {
    cx.fillStyle = (r + c) % 2 ? '#2c7638' : '#338641';
    cx.fillRect(X(-P.width/2 + c*CW), Y(P.length - r*CL), CW*S, CL*S); }
  cx.strokeStyle = '#ffffff'; cx.lineWidth = 2;
  cx.strokeRect(X(-P.width/2), Y(P.length), P.width*S, P.length*S);
  const pw = Math.min(40.32, P.width), pd = Math.min(16.5, P.length/3);
  cx.strokeRect(X(-pw/2), Y(P.length), pw*S, pd*S);
  cx.beginPath(); cx.arc(X(0), Y(0), 9.15*S, Math.PI, 2*Math.PI); cx.stroke();
  cx.lineWidth = 5; cx.beginPath(); cx.moveTo(X(-P.goal_width/2), Y(P.length));
  cx.lineTo(X(P.goal_width/2), Y(P.length)); cx.stroke();
  cx.strokeStyle = 'rgba(255,255,255,.45)'; cx.lineWidth = 1; cx.setLineDash([6, 5]);
  for (let c = 1; c < GW; c++){ cx.beginPath(); cx.moveTo(X(-P.width/2 + c*CW), Y(P.length));
    cx.lineTo(X(-P.width/2 + c*CW), Y(0)); cx.stroke(); }
  for (let r = 1; r < GH; r++){ cx.beginPath(); cx.moveTo(X(-P.width/2), Y(P.length - r*CL));
    cx.lineTo(X(P.width/2), Y(P.length - r*CL)); cx.stroke(); }
  cx.setLineDash([]);
  cx.fillStyle = 'rgba(255,255,255,.7)'; cx.font = '12px sans-serif';
  for (let h = 1; h <= GW*GH; h++){ const [x, y] = cellRect(h); cx.fillText(h, x + 4, y + 14); }
}
function arrow(x0, y0, x1, y1, col, dash){
  cx.strokeStyle = col; cx.fillStyle = col; cx.lineWidth = 2; cx.setLineDash(dash || []);
  cx.beginPath(); cx.moveTo(x0, y0); cx.lineTo(x1, y1); cx.stroke(); cx.setLineDash([]);
  const a = Math.atan2(y1 - y0, x1 - x0);
  cx.beginPath(); cx.moveTo(x1, y1); cx.lineTo(x1 - 9*Math.cos(a - .4), y1 - 9*Math.sin(a - .4));
  cx.lineTo(x1 - 9*Math.cos(a + .4), y1 - 9*Math.sin(a + .4)); cx.fill();
}
const ESC = {'&': '&amp;', '<': '&lt;', '>': '&gt;'};
function esc(s){ return String(s).replace(/[&<>]/g, c => ESC[c]); }
function draw(i){
  const k = T[i]; lines();
  const who = +shadeSel.value, u = k.memberships[who];
  for (let h = 1; h <= u.length; h++) if (u[h-1] > 0.005) {
    const [x, y, w, hh] = cellRect(h); cx.fillStyle = 'rgba(255,235,59,' + (0.75*u[h-1]) + ')';
    cx.fillRect(x, y, w, hh);
    cx.fillStyle = 'rgba(0,0,0,.55)'; cx.font = '11px sans-serif';
    cx.fillText(u[h-1].toFixed(2), x + w - 34, y + hh - 6); }
  // Each object's place home: an outline in its colour.
  k.homes.forEach((h, j) => { const [x, y, w, hh] = cellRect(h);
    cx.strokeStyle = j < N ? colour(H.roster[j]) : '#fff'; cx.lineWidth = j === who ? 3 : 1.5;
    cx.strokeRect(x + 2 + 2*j, y + 2 + 2*j, w - 4 - 4*j, hh - 4 - 4*j); });
  // Arrows for what each robot did: white dashed where it runs, yellow where the ball goes.
  k.decisions.forEach(d => { const p = k.positions[d.robot], b = k.positions[N];
    const act = d.action || '';
    if (act.startsWith('runs toward') && d.robot_to){ const [x1, y1] = centre(d.robot_to);
      arrow(X(p[1]), Y(p[0]), x1, y1, 'rgba(255,255,255,.9)', [5, 4]); }
    if (act === 'runs at the ball')
      arrow(X(p[1]), Y(p[0]), X(b[1]), Y(b[0]), 'rgba(255,255,255,.9)', [5, 4]);
    if (act.startsWith('carries')){
      const [x1, y1] = d.ball_to ? centre(d.ball_to) : [X(0), Y(P.length)];
      arrow(X(b[1]), Y(b[0]), x1, y1, '#ffe14d'); }
    if (act === 'shoots') arrow(X(b[1]), Y(b[0]), X(0), Y(P.length), '#ffe14d'); });
  H.roster.forEach((a, j) => { const p = k.positions[j];
    cx.fillStyle = colour(a); cx.strokeStyle = '#fff'; cx.lineWidth = 2;
    cx.beginPath(); cx.arc(X(p[1]), Y(p[0]), 8, 0, 2*Math.PI); cx.fill(); cx.stroke();
    cx.fillStyle = '#fff'; cx.font = 'bold 11px sans-serif';
    cx.fillText(a.name, X(p[1]) + 10, Y(p[0]) - 8); });
  const b = k.positions[N];
  cx.fillStyle = '#fff'; cx.strokeStyle = '#000'; cx.lineWidth = 1.5;
  cx.beginPath(); cx.arc(X(b[1]), Y(b[0]), 5, 0, 2*Math.PI); cx.fill(); cx.stroke();
  document.getElementById('tick').textContent = 'tick ' + k.t + ' / ' + (T.length - 1) +
    ' · attack ' + (k.attack + 1) + ' · goals ' + k.score;
  document.getElementById('events').textContent = k.events.join(' · ');
  document.getElementById('decisions').innerHTML = k.decisions.map(d => {
    const a = H.roster[d.robot], v = d.view;
    const kb = d.kb ? ' <span class="kb-' + d.kb + '">KB ' + d.kb + '</span>' : '';
    return '<div class="card"><h2>' + esc(a.name) + ': ' + esc(d.kind) +
      (d.robot_to ? ' → home ' + d.robot_to : '') +
      (d.ball_to ? ', ball → ' + d.ball_to : '') + kb +
      '</h2><table><tr><td>robot home</td><td>' + v.robot + '</td><td>ball home</td><td>' + v.ball +
      '</td><td>occupied</td><td>' + (v.occupied.join(', ') || 'none') + '</td></tr></table>' +
      '<div>rule: ' + esc(d.rule || '—') + ' · does: ' + esc(d.action || '') + '</div>' +
      '<pre>' + esc(d.explanation) + '</pre></div>';
  }).join('');
  slider.value = i;
}
let timer = null;
function play(){
  if (timer){ clearInterval(timer); timer = null; playBtn.textContent = '▶ play'; return; }
  playBtn.textContent = '❚❚ pause';
  timer = setInterval(() => { const i = +slider.value + 1;
    if (i >= T.length){ play(); return; } draw(i); }, +document.getElementById('speed').value); }
playBtn.onclick = play;
document.getElementById('speed').onchange = () => { if (timer){ play(); play(); } };
document.getElementById('back').onclick = () => draw(Math.max(0, +slider.value - 1));
document.getElementById('fwd').onclick = () => draw(Math.min(T.length - 1, +slider.value + 1));
slider.oninput = () => draw(+slider.value);
shadeSel.onchange = () => draw(+slider.value);
document.addEventListener('keydown', e => {
  if (e.target.tagName === 'SELECT') return;
  if (e.key === ' '){ e.preventDefault(); play(); }
  else if (e.key === 'ArrowRight') draw(Math.min(T.length - 1, +slider.value + 1));
  else if (e.key === 'ArrowLeft') draw(Math.max(0, +slider.value - 1));
  else if (e.key === 'Home') draw(0); else if (e.key === 'End') draw(T.length - 1); });
// Jump list: the ticks where an attack ended or the knowledge base missed (and learned).
const marks = [];
T.forEach((k, i) => {
  k.events.forEach(e => { if (['goal', 'wide', 'tackle', 'save', 'out', 'back', 'timeout']
    .includes(e)) marks.push([i, e]); });
  if (k.decisions.some(d => d.kb === 'miss')) marks.push([i, 'KB miss']); });
const jump = document.getElementById('jump');
marks.forEach(([i, e]) => { const b = document.createElement('button');
  b.textContent = e + ' @' + T[i].t; b.className = 'mark' + (e === 'goal' ? ' goal' : '');
  b.onclick = () => draw(i); jump.appendChild(b); });
const start = new URLSearchParams(location.search).get('t');
draw(Math.min(T.length - 1, Math.max(0, +(start || 0))));
document.body.dataset.drawn = 'yes';
})();
"""


def _summary_line(summary: dict[str, Any]) -> str:
    bits = [f"{summary.get('goals', 0)} goals in {summary.get('attacks', 0)} attacks"]
    if "kb_rules_before" in summary:
        bits.append(f"knowledge base {summary['kb_rules_before']} → "
                    f"{summary['kb_rules_after']} rules ({summary.get('hits', 0)} hits, "
                    f"{summary.get('misses', 0)} misses)")
    bits.append(f"{summary.get('collisions', 0)} collisions with occupied homes")
    return " · ".join(bits)


def replay_html(log: dict[str, Any], *, title: str = "etkb match") -> str:
    """The replay page for a match log (``{"header", "summary", "ticks"}``) as HTML text."""
    for key in ("header", "ticks"):
        if key not in log:
            raise ValueError(f"log must have a {key!r} entry, actual keys: {sorted(log)}")
    if not log["ticks"]:
        raise ValueError("log must hold at least one tick, actual value: 0 ticks")
    header, summary = log["header"], log.get("summary", {})
    # "</" would end the script element early; JSON allows "<\/" for it.
    data = json.dumps(log, separators=(",", ":"), ensure_ascii=False).replace("</", "<\\/")
    deciders = ", ".join(header.get("deciders", [])) or "?"
    roster = "".join(
        f'<span style="background:{c}"></span>{html.escape(label)}'
        for c, label in (("#1f5fd1", "ours"), ("#d0312d", "defenders"),
                         ("#f29d12", "goalkeeper"), ("#ffffff", "ball")))
    return (
        "<!doctype html><html lang='en'><head><meta charset='utf-8'>"
        "<meta name='viewport' content='width=device-width,initial-scale=1'>"
        f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>"
        f"<header><h1>{html.escape(title)}: seed {header.get('seed')}, decider "
        f"{html.escape(deciders)}</h1><p>{html.escape(_summary_line(summary))}</p></header>"
        "<main><div><canvas id='pitch' width='728' height='573'></canvas>"
        f"<div class='legend'>{roster} · shading: membership degrees of "
        "<select id='shade'></select></div></div>"
        "<aside><div class='controls'><button id='play'>▶ play</button>"
        "<button id='back' title='one tick back'>◀</button>"
        "<button id='fwd' title='one tick on'>▶</button>"
        "<input id='t' type='range' min='0' value='0' aria-label='tick'>"
        "<select id='speed' title='ms per tick'><option value='200'>slow</option>"
        "<option value='100' selected>1×</option><option value='40'>fast</option></select></div>"
        "<div id='tick'></div><div id='events' class='events'></div><div id='decisions'></div>"
        "<div class='card'><h2>jump to</h2><div id='jump'></div></div>"
        "</aside></main>"
        f"<script id='match-log' type='application/json'>{data}</script>"
        f"<script>{_JS}</script></body></html>\n"
    )


def write_replay(path: str | Path, log: dict[str, Any], *, title: str = "etkb match") -> Path:
    """Write the replay page of ``log`` to ``path``; returns the path."""
    path = Path(path)
    atomic_write(path, replay_html(log, title=title))
    return path
