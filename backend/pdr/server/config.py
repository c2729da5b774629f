"""Deployment settings of the server: one object, read from ``PDR_*`` environment variables.

Everything an operator sets for a deployment lives here (the pipeline's thresholds are not
deployment settings: they are :mod:`pdr.settings` and the profiles of the store). Each field
reads the environment variable ``PDR_<FIELD NAME>``, e.g. ``PDR_DATA_DIR``,
``PDR_OPERATOR_TOKEN``, ``PDR_CORS_ORIGINS`` (comma-separated or a JSON list).
"""

from __future__ import annotations

import secrets
from pathlib import Path
from typing import Annotated, Literal

from pydantic import Field, SecretStr, field_validator
from pydantic_settings import BaseSettings, NoDecode, SettingsConfigDict

from .. import repository


def _bundled(name: str) -> Path | None:
    """The repository's folder ``name``, if it is there (not when installed from a wheel)."""
    folder = repository.ROOT / name
    return folder if folder.is_dir() else None


#: Addresses to listen on that only this machine can reach, and the names it reaches them by
#: (IPv6 literals in brackets, as a Host header writes them).
LOOPBACK_HOSTS = frozenset({"127.0.0.1", "localhost", "::1"})
LOOPBACK_NAMES = ("localhost", "127.0.0.1", "[::1]")


class ServerConfig(BaseSettings):
    """Where the data lives, who may change it, and the limits that protect the server."""

    model_config = SettingsConfigDict(env_prefix="PDR_", frozen=True, extra="forbid")

    data_dir: Path = Field(default=Path("pdr-data"), description="Folder of the SQLite "
                           "database, recordings/ and maps/ (created when missing).")
    host: str = Field(default="127.0.0.1", description="Interface to listen on.")
    port: int = Field(default=8000, ge=0, le=65535, description="TCP port (0: any free one).")
    operator_token: SecretStr | None = Field(
        default=None, description="Bearer token for every action that changes something; "
        "`pdr serve` generates and prints one when unset.")
    cors_origins: Annotated[tuple[str, ...], NoDecode] = Field(
        default=(), description="Origins allowed to call the API from a browser.")
    allowed_hosts: Annotated[tuple[str, ...], NoDecode] = Field(
        default=(), description="Host names the server answers to (the request's Host "
        "header; `*.example.com` for a domain, `*` for any). Empty: the loopback names "
        "when `host` is a loopback address (a web page elsewhere cannot reach the server "
        "by renaming itself, DNS rebinding), else any.")
    max_upload_bytes: int = Field(default=64 * 2**20, ge=1024, le=2**33,
                                  description="Largest recording upload (bytes).")
    max_image_bytes: int = Field(default=16 * 2**20, ge=1024, le=2**30,
                                 description="Largest map image upload (bytes).")
    max_body_bytes: int = Field(default=2**20, ge=1024, le=2**28,
                                description="Largest request body of any other request (bytes).")
    max_ws_message_bytes: int = Field(default=64 * 1024, ge=1024, le=2**24,
                                      description="Largest WebSocket message from a client.")
    ws_compression: bool = Field(
        default=False, description="Offer WebSocket per-message compression (deflate). It "
        "shrinks the live stream's JSON some fourfold, but the server compresses every "
        "message once per viewer: with many handsets and viewers, most of the server's "
        "time.")
    client_queue: int = Field(default=1024, ge=8, le=1_000_000,
                              description="Messages waiting per WebSocket client before the "
                              "oldest droppable ones are dropped.")
    stall_timeout_s: float = Field(default=5.0, gt=0.0, le=600.0,
                                   description="A client that takes no message for this long "
                                   "while some wait is disconnected (s).")
    stale_after_s: float = Field(default=2.0, gt=0.0, le=3600.0,
                                 description="A handset with no sample for this long is stale (s).")
    offline_after_s: float = Field(default=10.0, gt=0.0, le=86400.0,
                                   description="A handset with no sample for this long is "
                                   "offline and raises the 'silent' alarm (s).")
    no_movement_s: float = Field(default=30.0, gt=0.0, le=86400.0,
                                 description="An online handset without a step for this long "
                                 "raises the 'no_movement' alarm (s).")
    live_feed_interval_s: float = Field(default=0.02, ge=0.0, le=1.0,
                                        description="Least time between two runs of a live "
                                        "handset's pipeline; frames in between are batched (s).")
    live_worker: Literal["process", "thread"] = Field(
        default="process", description="Where the handsets' serial reading and pipelines "
        "run: a process of their own (the web server stays responsive under load), or a "
        "thread of the server's process.")
    handsets_per_worker: int = Field(
        default=100, ge=1, le=150, description="Handsets one live worker serves; more start "
        "another worker (pyserial waits with select(), which takes file descriptors below "
        "1024 only, and each port holds five).")
    device_ports: str = Field(
        default=r"^/dev/(tty(USB|ACM|S|AMA)\d+|pts/\d+|serial/by-id/.+|cu\..+|tty\..+)$",
        description="Regular expression a serial port's resolved path must match.")
    analysis_cache_entries: int = Field(default=500, ge=0, le=1_000_000,
                                        description="Analyses kept in the cache.")
    analysis_cache_mb: float = Field(default=256.0, ge=0.0, le=1e6,
                                     description="Most the analysis cache may hold (MB of "
                                     "JSON); the oldest analyses go first.")
    seed_bundled: bool = Field(default=True, description="Load the bundled maps and demo "
                               "recordings on first start.")
    bundled_maps: Path | None = Field(default_factory=lambda: _bundled("maps"),
                                      description="Folder of bundled maps (pdr-map JSON).")
    bundled_recordings: Path | None = Field(default_factory=lambda: _bundled("recordings"),
                                            description="Folder of bundled demo recordings.")
    frontend_dist: Path | None = Field(
        default_factory=lambda: repository.ROOT / "frontend" / "dist",
        description="The built dashboard to serve at /.")

    @field_validator("cors_origins", "allowed_hosts", mode="before")
    @classmethod
    def _split_list(cls, value: object) -> object:
        """Accept ``a,b`` and ``["a", "b"]`` from the environment as well as a list (``[::1],a``
        is a list of two: an IPv6 host is written in brackets)."""
        if isinstance(value, str):
            text = value.strip()
            if text.startswith("["):
                import json

                try:
                    listed = json.loads(text)
                except ValueError:
                    listed = None
                if isinstance(listed, list):
                    return tuple(listed)
            return tuple(part.strip() for part in text.split(",") if part.strip())
        return value

    @field_validator("allowed_hosts")
    @classmethod
    def _host_patterns(cls, value: tuple[str, ...]) -> tuple[str, ...]:
        """A name, ``*.domain`` or ``*``."""
        for pattern in value:
            wild = pattern.count("*")
            if not pattern or (wild and pattern != "*" and not (
                    wild == 1 and pattern.startswith("*.") and len(pattern) > 2)):
                raise ValueError(f"{pattern!r} is not a host name, '*.domain' or '*'")
        return value

    def trusted_hosts(self) -> list[str]:
        """The Host header values answered: ``allowed_hosts``, or by default the loopback
        names for a loopback ``host`` and any name otherwise."""
        if self.allowed_hosts:
            return list(self.allowed_hosts)
        if self.host in LOOPBACK_HOSTS or self.host.startswith("127."):
            return sorted({*LOOPBACK_NAMES, self.host})
        return ["*"]

    def token(self) -> str:
        """The operator token (call :meth:`with_token` first if it may be unset)."""
        if self.operator_token is None:
            raise ValueError("no operator token set")
        return self.operator_token.get_secret_value()

    def with_token(self) -> tuple[ServerConfig, bool]:
        """This config with an operator token, generated if unset; and whether it was."""
        if self.operator_token is not None and self.operator_token.get_secret_value():
            return self, False
        token = SecretStr(secrets.token_urlsafe(24))
        return self.model_copy(update={"operator_token": token}), True
