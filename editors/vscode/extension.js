// Starts `genhrlc lsp` (or the command in the `genhrl.server.command` setting) for .genhrl files.
const vscode = require("vscode");
const { LanguageClient } = require("vscode-languageclient/node");

let client;

function activate() {
  const [command, ...args] = vscode.workspace.getConfiguration("genhrl").get("server.command", ["genhrlc", "lsp"]);
  client = new LanguageClient(
    "genhrl",
    "genhrlc language server",
    { command, args },
    { documentSelector: [{ language: "genhrl" }] }
  );
  return client.start();
}

function deactivate() {
  return client ? client.stop() : undefined;
}

module.exports = { activate, deactivate };
