-- hpd.lua: .hpd files in Neovim (0.7 and later), served by `hpdc lsp`.
-- Copy it to ~/.config/nvim/plugin/hpd.lua, or `dofile` it from init.lua.
-- If `hpdc` is not on PATH: vim.g.hpdc_path = "/path/to/hpdc" (before).
-- One server per project root (the nearest folder with an hpdc.toml, else
-- the file's folder); every .hpd buffer below it attaches to it.
vim.api.nvim_create_autocmd({ "BufRead", "BufNewFile" }, {
  pattern = "*.hpd",
  callback = function() vim.bo.filetype = "hpd" end,
})

local servers = {}

vim.api.nvim_create_autocmd("FileType", {
  pattern = "hpd",
  callback = function(args)
    local buf = args.buf
    vim.bo[buf].commentstring = "// %s"
    local folder = vim.fn.fnamemodify(vim.api.nvim_buf_get_name(buf), ":p:h")
    local marker = vim.fn.findfile("hpdc.toml", folder .. ";")
    local root = marker ~= "" and vim.fn.fnamemodify(marker, ":p:h") or folder
    local id = servers[root]
    if not (id and vim.lsp.get_client_by_id(id)) then
      id = vim.lsp.start_client({
        name = "hpdc",
        cmd = { vim.g.hpdc_path or "hpdc", "lsp" },
        root_dir = root,
      })
      servers[root] = id
    end
    if id then vim.lsp.buf_attach_client(buf, id) end
  end,
})
