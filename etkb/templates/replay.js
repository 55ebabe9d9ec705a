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
function kbNote(d){
  if (!d.kb) return '';
  if (d.kb === 'hit') return ' · <span class="kb-hit">KB hit</span>';
  const why = d.kb === 'loop' ? 'KB miss (a loop)' : 'KB miss';
  const learned = d.rule.startsWith('kb rule') ? ': learned ' + esc(d.rule) + ', stored'
                                                : ': nothing learned';
  return ' · <span class="kb-miss">' + why + learned + '</span>';
}
function label(text, x, y){
  // On a dark plate, so that a name never sits unreadable on a line of the field.
  cx.font = 'bold 11px sans-serif'; const w = cx.measureText(text).width;
  cx.fillStyle = 'rgba(0,0,0,.55)'; cx.fillRect(x - 2, y - 11, w + 4, 14);
  cx.fillStyle = '#fff'; cx.fillText(text, x, y);
}
function banner(text){
  cx.font = 'bold 64px sans-serif'; const w = cx.measureText(text).width;
  cx.fillStyle = 'rgba(0,0,0,.45)'; cx.fillRect((cv.width - w)/2 - 16, cv.height/2 - 60, w + 32, 80);
  cx.fillStyle = '#ffe14d'; cx.fillText(text, (cv.width - w)/2, cv.height/2);
}
function draw(i){
  const k = T[i]; lines();
  const who = +shadeSel.value, u = k.memberships[who];
  for (let h = 1; h <= u.length; h++) if (u[h-1] > 0.005) {
    const [x, y, w, hh] = cellRect(h); cx.fillStyle = 'rgba(255,235,59,' + (0.75*u[h-1]) + ')';
    cx.fillRect(x, y, w, hh); }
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
    label(a.name, X(p[1]) + 10, Y(p[0]) - 8); });
  const b = k.positions[N];
  cx.fillStyle = '#fff'; cx.strokeStyle = '#000'; cx.lineWidth = 1.5;
  cx.beginPath(); cx.arc(X(b[1]), Y(b[0]), 5, 0, 2*Math.PI); cx.fill(); cx.stroke();
  // The membership degrees last, each on a light plate: no name label ever covers one.
  cx.font = '11px sans-serif';
  for (let h = 1; h <= u.length; h++) if (u[h-1] > 0.005) {
    const [x, y, w, hh] = cellRect(h), text = u[h-1].toFixed(2);
    const tw = cx.measureText(text).width;
    cx.fillStyle = 'rgba(255,255,255,.8)'; cx.fillRect(x + w - tw - 8, y + hh - 18, tw + 4, 14);
    cx.fillStyle = '#111'; cx.fillText(text, x + w - tw - 6, y + hh - 7); }
  // Both numbers are ticks of the match (the jump list's "@t" too), never a row index.
  document.getElementById('tick').textContent = 'tick ' + k.t + ' of ' + T[T.length - 1].t +
    ' · attack ' + (k.attack + 1) + ' · goals ' + k.score;
  document.getElementById('events').textContent = k.events.join(' · ');
  document.getElementById('decisions').innerHTML = k.decisions.map(d => {
    // The heading says what the robot does this tick; the decision behind it follows,
    // so a card never reads as if the robot did what it only decided.
    const a = H.roster[d.robot], v = d.view, act = d.action || d.kind;
    const decided = esc(d.kind) + (d.robot_to ? ' → home ' + d.robot_to : '') +
      (d.ball_to ? ', ball → ' + d.ball_to : '');
    // A robot that waits (a teammate has the ball) carries out nothing of its rule's move.
    const waits = act.startsWith('waits');
    const line = waits
      ? '<div class="not-done">its rule would have it ' + decided + kbNote(d) +
        ', not carried out: it waits</div>'
      : '<div>decided: ' + decided + kbNote(d) + '</div>';
    const here = k.homes[d.robot];
    const home = v.robot === here ? String(v.robot)
      : v.robot + ' as the rules read it (it stands in ' + here + ')';
    return '<div class="card"><h2>' + esc(a.name) + ': ' + esc(act) + '</h2>' + line +
      '<table><tr><td>robot home</td><td>' + home + '</td><td>ball home</td><td>' + v.ball +
      '</td><td>occupied</td><td>' + (v.occupied.join(', ') || 'none') + '</td></tr></table>' +
      '<div>rule: ' + esc(d.rule || '—') + '</div>' +
      '<pre>' + esc(d.explanation) + '</pre></div>';
  }).join('');
  const goal = k.events.includes('goal');
  document.getElementById('events').className = 'events' + (goal ? ' goal' : '');
  if (goal) banner('GOAL');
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
