// The rule studio's page (etkb studio): the rule text in CodeMirror, linted by `etkb lsp`
// through the studio's relay, and the field beside it, where a click sets the situation
// and the engine's decision for the text as edited appears.
import {EditorState} from "@codemirror/state"
import {EditorView, keymap, lineNumbers, highlightActiveLine, drawSelection} from "@codemirror/view"
import {defaultKeymap, history, historyKeymap} from "@codemirror/commands"
import {lintGutter, forEachDiagnostic} from "@codemirror/lint"
import {LSPClient, languageServerExtensions} from "@codemirror/lsp-client"

const state = JSON.parse(document.getElementById("studio-state").textContent)
const $ = id => document.getElementById(id)
const say = text => { $("status").textContent = text }

// The language server's messages: posted one at a time, in order (the server reads a
// document's changes in the order they were made), and read from one event stream.
function relay() {
  return new Promise((resolve, reject) => {
    let handlers = [], session = null, chain = Promise.resolve()
    const events = new EventSource("lsp/events")
    const post = message => fetch("lsp?session=" + encodeURIComponent(session), {
      method: "POST", headers: {"Content-Type": "application/json"}, body: message})
      .then(r => { if (!r.ok) r.text().then(t => say("language server: " + t)) },
            () => say("language server: the studio does not answer (is it still running?)"))
    events.addEventListener("session", e => {
      session = e.data
      resolve({
        send(message) { chain = chain.then(() => post(message)) },
        subscribe(h) { handlers.push(h) },
        unsubscribe(h) { handlers = handlers.filter(x => x !== h) },
      })
    })
    events.addEventListener("message", e => { for (const h of handlers) h(e.data) })
    events.addEventListener("ended", () => {
      events.close(); say("the language server has ended: reload the page")
    })
    events.onerror = () => {
      // A new stream would be a new server that never saw this document: stop here.
      events.close()
      if (session === null) reject(new Error("the studio started no language server"))
      else say("the connection to the studio is lost: reload the page")
    }
  })
}

// -- the problems, listed under the editor as the linter reports them -------------------
let shownProblems = ""
function listProblems(view) {
  const found = []
  forEachDiagnostic(view.state, (d, from) => {
    found.push({line: view.state.doc.lineAt(from).number, severity: d.severity,
                message: d.message, from})
  })
  const key = JSON.stringify(found)
  if (key === shownProblems) return
  shownProblems = key
  const list = $("problems")
  list.replaceChildren(...found.map(p => {
    const li = document.createElement("li")
    li.className = p.severity
    const go = document.createElement("button")
    go.className = "link"
    go.textContent = "line " + p.line
    go.onclick = () => { view.dispatch({selection: {anchor: p.from}, scrollIntoView: true}); view.focus() }
    li.append(go, ": " + p.message)
    return li
  }))
}

// -- the situation and the decision ---------------------------------------------------
const situation = {robot: 1, ball: 12, occupied: [6]}
let asked = 0, editor = null, timer = null

function describe() {
  const occ = situation.occupied.length ? situation.occupied.join(", ") : "none"
  $("situation").textContent =
    `robot ${situation.robot} · ball ${situation.ball} · occupied ${occ}` +
    ($("contested").checked ? " · contested" : "")
}

async function decide() {
  const mine = ++asked
  describe()
  let answer
  try {
    const r = await fetch("decide", {method: "POST", headers: {"Content-Type": "application/json"},
      body: JSON.stringify({text: editor.state.doc.toString(), ...situation,
                            contested: $("contested").checked})})
    answer = r.ok ? await r.json() : {error: await r.text()}
  } catch (e) {
    answer = {error: "the studio does not answer (is it still running?)"}
  }
  if (mine !== asked) return  // a later question is on its way
  if (answer.svg) $("field").innerHTML = answer.svg
  const out = $("decision")
  out.replaceChildren()
  const line = (tag, text, cls) => {
    const el = document.createElement(tag); el.textContent = text
    if (cls) el.className = cls
    out.append(el); return el
  }
  if (answer.error) {
    line("p", answer.error, "error-line")
    document.body.dataset.decided = "error"
    return
  }
  const d = answer.decision
  line("h2", answer.headline)
  if (d.condition !== null) {
    const rule = line("p", "", "rule")
    const name = d.row !== null ? `row ${d.row}` : "rule"
    if (d.line !== null) {
      const go = document.createElement("button")
      go.className = "link"; go.textContent = `${name}, line ${d.line}`
      go.onclick = () => {
        const at = editor.state.doc.line(Math.min(d.line, editor.state.doc.lines)).from
        editor.dispatch({selection: {anchor: at}, scrollIntoView: true}); editor.focus()
      }
      rule.append(go, ": ")
    } else rule.append(name + ": ")
    paperText(rule, `${d.condition} -> ${answer.trace}`)
  }
  paperText(line("pre", ""), d.explanation)
  document.body.dataset.decided = d.legal ? d.move : "none"
}

// A text in the paper's notation, its tie groups <u>6-2</u> underlined (as text: the
// rule file's words never become markup).
function paperText(el, text) {
  text.split(/(<u>.*?<\/u>)/).forEach(part => {
    if (part.startsWith("<u>")) {
      const u = document.createElement("u"); u.textContent = part.slice(3, -4); el.append(u)
    } else if (part) el.append(part)
  })
  return el
}

function soon() { clearTimeout(timer); timer = setTimeout(decide, 250) }

function clicked(event) {
  const home = document.elementsFromPoint(event.clientX, event.clientY)
    .map(el => el.dataset && el.dataset.home).find(Boolean)
  if (!home) return
  const h = Number(home), sets = document.querySelector("input[name=sets]:checked").value
  if (sets === "occupied") {
    const at = situation.occupied.indexOf(h)
    if (at >= 0) situation.occupied.splice(at, 1)
    else situation.occupied.push(h)
    situation.occupied.sort((a, b) => a - b)
  } else situation[sets] = h
  decide()
}

async function main() {
  $("name").textContent = state.name
  let client = null
  try {
    client = new LSPClient({extensions: languageServerExtensions(), notificationHandlers: {
                              // the lint code leads the message, as `etkb lint` prints it;
                              // false: the client's own handler then shows them
                              "textDocument/publishDiagnostics": (_, params) => {
                                for (const d of params.diagnostics)
                                  if (d.code && !d.message.startsWith(d.code))
                                    d.message = `${d.code} ${d.message}`
                                return false
                              }},
                            // a language server starting on a busy machine takes seconds
                            timeout: 30000})
      .connect(await relay())
    say("language server: etkb lsp")
  } catch (e) {
    say("no language server (" + e.message + "): the text is not linted")
  }
  editor = new EditorView({
    parent: $("editor"),
    state: EditorState.create({
      doc: state.text,
      extensions: [
        lineNumbers(), history(), drawSelection(), highlightActiveLine(), lintGutter(),
        keymap.of([...defaultKeymap, ...historyKeymap]),
        EditorView.updateListener.of(u => { listProblems(u.view); if (u.docChanged) soon() }),
        ...(client ? [client.plugin(state.uri, "etr")] : []),
      ],
    }),
  })
  // pointerup, not click: an answer redraws the field, and a click whose press landed on
  // the drawing it replaced is never fired (the home under the release is what was meant)
  $("field").addEventListener("pointerup", event => { if (event.button === 0) clicked(event) })
  $("contested").addEventListener("change", decide)
  window.studio = {editor, situation, decide}  // for a console (and the browser test)
  await decide()
  document.body.dataset.ready = "yes"
}

main()
