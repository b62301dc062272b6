// The VS Code client of `hpdc lsp`: starts the configured hpdc binary as
// a language server on stdio for .hpd files, and restarts it when its
// setting changes. Every feature is the server's; nothing is computed here.
"use strict";
const vscode = require("vscode");
const { LanguageClient } = require("vscode-languageclient/node");

let client;

function start() {
  const config = vscode.workspace.getConfiguration("hpd.server");
  const command = config.get("path") || "hpdc";
  const args = ["lsp", ...(config.get("args") || [])];
  client = new LanguageClient(
    "hpd",
    "hpdc lsp",
    { run: { command, args }, debug: { command, args } },
    { documentSelector: [{ scheme: "file", language: "hpd" }] }
  );
  return client.start();
}

async function activate(context) {
  context.subscriptions.push(
    vscode.workspace.onDidChangeConfiguration(async (e) => {
      if (e.affectsConfiguration("hpd.server")) {
        if (client) await client.stop();
        await start();
      }
    })
  );
  await start();
}

function deactivate() {
  return client ? client.stop() : undefined;
}

module.exports = { activate, deactivate };
