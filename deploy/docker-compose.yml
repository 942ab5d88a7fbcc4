# N chaindyn replicas behind nginx, sharing one data volume.
#   DOCKER_BUILDKIT=1 docker compose -f deploy/docker-compose.yml up --build --scale chaindyn=4
# Any replica can serve any simulation's frames and any uploaded robot: all durable state is
# in the shared data volume (atomic writes), nothing is kept only in a replica's memory.
services:
  chaindyn:
    build:
      context: ..
      dockerfile: Dockerfile
    image: chaindyn:latest
    environment:   # configuration by environment: CHAINDYN_<FLAG> (chaindyn-server --help)
      CHAINDYN_PORT: "8080"
      CHAINDYN_THREADS: "64"
      # Behind nginx every request comes from nginx's address: one client may use every worker.
      CHAINDYN_MAX_CLIENT_WORKERS: "64"
      CHAINDYN_MAX_CLIENT_CONNECTIONS: "4096"
      # The per-client shares (results, uploads) count the client nginx names in X-Forwarded-For,
      # believed from the compose network's private addresses only (the server is not published).
      CHAINDYN_TRUSTED_PROXIES: "10.0.0.0/8,172.16.0.0/12,192.168.0.0/16"
    stop_grace_period: 15s   # the server's 10 s shutdown grace + margin
    volumes:
      - chaindyn-data:/var/lib/chaindyn/data
    deploy:
      replicas: 3
    restart: unless-stopped
    expose:
      - "8080"
  nginx:
    image: nginx:1.22
    depends_on:
      - chaindyn
    ports:
      - "8080:80"
    volumes:
      - ./nginx.conf:/etc/nginx/nginx.conf:ro
volumes:
  chaindyn-data: {}
