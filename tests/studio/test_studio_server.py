"""The studio's server without a browser: what it answers, what it refuses, and the
language server behind its relay."""

import http.client
import json
import socket
import threading

import pytest
from click.testing import CliRunner

from etkb.cli import cli
from etkb.studio import server as studio_server
from etkb.studio.decide import decide_text
from etkb.studio.relay import Sessions
from etkb.studio.server import BUILD_HINT, StudioServer

RULES = "field 4x4 goal 2 3\nrule: robot 1 ball 12 -> 6-2-5\n"


@pytest.fixture
def running():
    server = StudioServer(RULES, "file:///tmp/mine.etr", "mine.etr", port=0,
                          sessions=Sessions(limit=1))
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield server
    server.shutdown()
    server.close()
    thread.join(10)


def _ask(server, method, path, body=None, headers=None):
    conn = http.client.HTTPConnection("127.0.0.1", server.port, timeout=30)
    sent = {"Host": f"127.0.0.1:{server.port}", **(headers or {})}
    conn.request(method, path, body=body, headers=sent)
    answer = conn.getresponse()
    return answer.status, answer.read().decode("utf-8")


def _decide(server, ask, **headers):
    return _ask(server, "POST", "/decide", json.dumps(ask),
                {"Content-Type": "application/json", **headers})


def test_it_listens_on_the_loopback_address_only(running):
    assert running.server_address[0] == "127.0.0.1"


def test_the_page_embeds_the_rule_text_and_loads_nothing_from_the_network(running):
    status, page = _ask(running, "GET", "/")
    assert status == 200
    state = json.loads(page.split('type="application/json">')[1].split("</script>")[0])
    assert state == {"text": RULES, "uri": "file:///tmp/mine.etr", "name": "mine.etr"}
    assert "http://" not in page and "https://" not in page


def test_a_rule_text_cannot_close_the_pages_script():
    page = studio_server._page({"text": "# </script><script>alert(1)</script>", "uri": "",
                                "name": ""}).decode()
    assert page.count("</script>") == 2  # the state's and the bundle's, nothing more


def test_another_host_or_another_sites_page_is_refused(running):
    assert _ask(running, "GET", "/", headers={"Host": "attacker.example:80"})[0] == 403
    status, why = _decide(running, {"text": RULES, "robot": 1, "ball": 12},
                          Origin="http://attacker.example")
    assert status == 403 and "own page" in why
    same = f"http://127.0.0.1:{running.port}"
    assert _decide(running, {"text": RULES, "robot": 1, "ball": 12}, Origin=same)[0] == 200


def test_only_the_bundle_is_served_from_static(running):
    assert _ask(running, "GET", "/static/../server.py")[0] == 404
    assert _ask(running, "GET", "/static/page.html")[0] == 404


def test_the_decide_endpoint_answers_as_etkb_decide_does(running):
    status, body = _decide(running, {"text": RULES, "robot": 1, "ball": 12, "occupied": [6]})
    answer = json.loads(body)
    assert status == 200 and answer["headline"] == "walk: the robot to 2"
    assert answer["decision"]["trace"] == "6-2-5" and answer["decision"]["line"] == 2
    assert answer["field"] == {"width": 4, "height": 4, "goals": [2, 3]}
    assert 'data-home="16"' in answer["svg"]


def test_the_trace_is_written_as_the_paper_writes_it():
    from etkb.lang.paper import paper_rules_path

    answer = decide_text(paper_rules_path().read_text(encoding="utf-8"), 1, 12, [])
    assert answer["trace"] == "<u>6-2</u>-5" and answer["decision"]["trace"] == "[6-2]-5"
    assert answer["decision"]["row"] == 3 and answer["rules"] == 211


def test_rules_that_do_not_parse_answer_with_their_place():
    answer = decide_text("rule: robot 1 bal 12 -> 6\n", 1, 12, [], path="mine.etr")
    assert answer == {"error": "the rules do not parse: mine.etr:1:15: E001 unexpected "
                               "character 'b'; expected 'ball'"}


def test_a_situation_off_the_field_is_named():
    answer = decide_text(RULES, 17, 12)
    assert "decision" not in answer and answer["error"].startswith("robot")
    assert "robot must be a home number" in decide_text(RULES, "1", 12)["error"]
    assert "occupied must be a list" in decide_text(RULES, 1, 12, "6")["error"]  # type: ignore[arg-type]


def test_bad_requests_are_refused_in_one_line(running):
    assert _ask(running, "POST", "/decide", "{}", {"Content-Type": "text/plain"})[0] == 415
    status, why = _decide(running, {"robot": 1})
    assert status == 400 and "rule text" in why
    status, why = _ask(running, "POST", "/decide", "not json",
                       {"Content-Type": "application/json"})
    assert status == 400 and "\n" not in why.strip()
    assert _ask(running, "POST", "/lsp?session=nope", "{}")[0] == 404
    assert _ask(running, "GET", "/nothing")[0] == 404


def _events(server):
    sock = socket.create_connection(("127.0.0.1", server.port), timeout=60)
    sock.sendall(f"GET /lsp/events HTTP/1.1\r\nHost: 127.0.0.1:{server.port}\r\n\r\n".encode())
    return sock, sock.makefile("rb")


def _next_event(stream):
    name, data = None, []
    while True:
        line = stream.readline().decode().rstrip("\n")
        if line.startswith("event: "):
            name = line[7:]
        elif line.startswith("data: "):
            data.append(line[6:])
        elif line == "" and name is not None:
            return name, "\n".join(data)


def test_the_relay_carries_messages_to_a_real_language_server_and_back(running):
    sock, stream = _events(running)
    try:
        assert stream.readline().startswith(b"HTTP/1.1 200")
        name, session = _next_event(stream)
        assert name == "session"
        # one page at a time here (limit=1): a second stream is told so
        assert _ask(running, "GET", "/lsp/events")[0] == 503
        uri = "file:///tmp/mine.etr"
        for message in (
                {"jsonrpc": "2.0", "id": 1, "method": "initialize",
                 "params": {"processId": None, "rootUri": None, "capabilities": {}}},
                {"jsonrpc": "2.0", "method": "initialized", "params": {}},
                {"jsonrpc": "2.0", "method": "textDocument/didOpen", "params": {
                    "textDocument": {"uri": uri, "languageId": "etr", "version": 1,
                                     "text": "rule: robot 1 bal 12 -> 6\n"}}}):
            assert _ask(running, "POST", f"/lsp?session={session}",
                        json.dumps(message))[0] == 204
        seen = {}
        while "textDocument/publishDiagnostics" not in seen:
            name, data = _next_event(stream)
            assert name == "message"
            message = json.loads(data)
            seen[message.get("method", message.get("id"))] = message
        assert seen[1]["result"]["serverInfo"]["name"] == "etkb"
        [diagnostic] = seen["textDocument/publishDiagnostics"]["params"]["diagnostics"]
        assert diagnostic["code"] == "E001" and diagnostic["range"]["start"]["line"] == 0
    finally:
        sock.close()


def test_closing_the_studio_ends_its_language_servers():
    sessions = Sessions()
    session = sessions.start()
    assert session is not None and session.process.poll() is None
    sessions.end_all()
    assert session.process.poll() is not None


def test_the_command_says_how_to_build_a_missing_bundle(monkeypatch, tmp_path):
    monkeypatch.setattr(studio_server, "bundle_path", lambda: tmp_path / "studio.js")
    result = CliRunner().invoke(cli, ["studio", "--no-browser"])
    assert result.exit_code == 1
    assert result.output == f"Error: {BUILD_HINT}\n"
    assert "make studio" in BUILD_HINT


def test_a_port_in_use_is_one_line(monkeypatch, tmp_path):
    (tmp_path / "studio.js").write_text("")
    monkeypatch.setattr(studio_server, "bundle_path", lambda: tmp_path / "studio.js")
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        result = CliRunner().invoke(cli, ["studio", "--no-browser", "--port", str(port)])
    assert result.exit_code == 1
    assert result.output == (f"Error: port {port} on 127.0.0.1 is in use; choose another "
                             "with --port N (0: any free port)\n")


def test_stopping_the_command_ends_its_language_servers(tmp_path):
    """`etkb studio` stopped (SIGTERM, as a service manager or Ctrl-C's SIGINT does) ends
    the language server it started for a page, and prints no traceback."""
    import os
    import signal
    import subprocess
    import sys
    import time

    if not studio_server.bundle_path().is_file():
        pytest.skip("the studio's bundle is not built (make studio)")
    proc = subprocess.Popen([sys.executable, "-m", "etkb", "studio", "--port", "0",
                             "--no-browser"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    try:
        line = proc.stdout.readline()
        assert line.startswith("etkb studio: http://127.0.0.1:"), line
        port = int(line.split("127.0.0.1:")[1].split("/")[0])
        server = type("S", (), {"port": port})
        sock, stream = _events(server)
        assert stream.readline().startswith(b"HTTP/1.1 200")
        assert _next_event(stream)[0] == "session"
        children = subprocess.run(["pgrep", "-P", str(proc.pid)], capture_output=True,
                                  text=True).stdout.split()
        assert len(children) == 1
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=30)
        sock.close()
        assert proc.returncode == 0 and err == "" and out == ""
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline:
            try:
                os.kill(int(children[0]), 0)
            except ProcessLookupError:
                break
            time.sleep(0.1)
        else:
            raise AssertionError("the language server outlived the studio")
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
