-- Neovim's built-in LSP client (0.7 and later) against `etkb lsp`, headless.
-- Opens ETKB_FILE, waits for the server's diagnostics, asks it to format the
-- buffer, and writes what the editor holds as JSON to ETKB_OUT; then quits.
local out = vim.env.ETKB_OUT
local function finish(result)
  local f = assert(io.open(out, 'w'))
  f:write(vim.fn.json_encode(result))
  f:close()
  vim.cmd('qall!')
end

vim.cmd('edit ' .. vim.fn.fnameescape(vim.env.ETKB_FILE))
local buf = vim.api.nvim_get_current_buf()
local id = vim.lsp.start_client({
  name = 'etkb',
  cmd = { vim.env.ETKB_PYTHON, '-m', 'etkb', 'lsp' },
  root_dir = vim.fn.getcwd(),
})
if not id then
  finish({ error = 'the client did not start' })
  return
end
vim.lsp.buf_attach_client(buf, id)

local got = vim.wait(30000, function() return #vim.diagnostic.get(buf) > 0 end, 50)
local result = { waited = got, diagnostics = {} }
for _, d in ipairs(vim.diagnostic.get(buf)) do
  local lsp = (d.user_data or {}).lsp or {}
  table.insert(result.diagnostics, {
    code = d.code or lsp.code, severity = d.severity, message = d.message,
    lnum = d.lnum, col = d.col, end_lnum = d.end_lnum, end_col = d.end_col,
  })
end

local client = vim.lsp.get_client_by_id(id)
local reply = client.request_sync('textDocument/formatting',
  vim.lsp.util.make_formatting_params({}), 30000, buf)
if reply and reply.result then
  vim.lsp.util.apply_text_edits(reply.result, buf, client.offset_encoding or 'utf-16')
end
result.formatted = table.concat(vim.api.nvim_buf_get_lines(buf, 0, -1, false), '\n')
client.stop()
finish(result)
