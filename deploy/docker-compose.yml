# N chaindyn replicas behind nginx, sharing one data volume.
#   docker compose -f deploy/docker-compose.yml up --build --scale chaindyn=4
# Any replica can serve any simulation's frames and any uploaded robot: all durable state is
# in the shared data volume (atomic writes), nothing is kept only in a replica's memory.
services:
  chaindyn:
    build:
      context: ..
      dockerfile: Dockerfile
    image: chaindyn:latest
    # Behind nginx every request comes from nginx's address: one client may use every worker.
    command: ["--host", "0.0.0.0", "--port", "8080", "--threads", "64", "--max-client-workers", "64",
              "--max-client-connections", "4096"]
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
