// Starts `missionc lsp` for .mission files.
const vscode = require("vscode");
const { LanguageClient } = require("vscode-languageclient/node");

let client;

function activate() {
  const command = vscode.workspace.getConfiguration("missionc").get("path") || "missionc";
  const server = { command, args: ["lsp"] };
  client = new LanguageClient(
    "missionc",
    "missionc",
    { run: server, debug: server },
    { documentSelector: [{ scheme: "file", language: "mission" }] }
  );
  return client.start();
}

function deactivate() {
  return client ? client.stop() : undefined;
}

module.exports = { activate, deactivate };
