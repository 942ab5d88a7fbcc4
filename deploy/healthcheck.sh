#!/bin/bash
# The image's HEALTHCHECK: GET /healthz on the port the server is configured with by the
# environment (CHAINDYN_PORT, CHAINDYN_HOST; the image sets both). Exit 0 only for a 200.
# Uses bash's /dev/tcp, so the runtime image needs no curl (libcurl and its TLS, LDAP, SSH
# and Kerberos libraries). A port given as a flag (`docker run IMAGE --port N`) is not seen
# here: configure the port by the environment when the health check matters.
set -u
host=${CHAINDYN_HOST:-127.0.0.1}
case $host in 0.0.0.0 | "" ) host=127.0.0.1 ;; :: | "[::]" ) host=::1 ;; esac
port=${CHAINDYN_PORT:-8080}
exec 3<>"/dev/tcp/$host/$port" || exit 1
printf 'GET /healthz HTTP/1.1\r\nHost: localhost\r\nConnection: close\r\n\r\n' >&3
IFS= read -r -t 2 status <&3 || exit 1
[[ $status == "HTTP/1."[01]" 200"* ]] || { echo "healthz: $status" >&2; exit 1; }
