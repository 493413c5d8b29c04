# Three daemons, each with its own server id and volume, and a one-shot client that sends a job
# through all of them (round_robin; the job's calls go to the server its id names).
#
#   docker compose -f docker/compose.cluster.yaml up --build
#
# tests/deploy/check_deploy.py checks the commands and runs the client's against a local daemon.
name: isocorr-cluster
x-daemon: &daemon
  image: isocorr:latest
  stop_grace_period: 40s
  restart: unless-stopped
services:
  isocorr-0:
    <<: *daemon
    build:
      context: ..
      dockerfile: docker/Dockerfile
    command: ["--listen", "0.0.0.0:50051", "--data-dir", "/var/lib/isocorr", "--metrics-listen", "0.0.0.0:9100",
              "--server-id", "isocorr-0", "--workers", "2"]
    volumes: ["data-0:/var/lib/isocorr"]
  isocorr-1:
    <<: *daemon
    command: ["--listen", "0.0.0.0:50051", "--data-dir", "/var/lib/isocorr", "--metrics-listen", "0.0.0.0:9100",
              "--server-id", "isocorr-1", "--workers", "2"]
    volumes: ["data-1:/var/lib/isocorr"]
    depends_on: [isocorr-0]
  isocorr-2:
    <<: *daemon
    command: ["--listen", "0.0.0.0:50051", "--data-dir", "/var/lib/isocorr", "--metrics-listen", "0.0.0.0:9100",
              "--server-id", "isocorr-2", "--workers", "2"]
    volumes: ["data-2:/var/lib/isocorr"]
    depends_on: [isocorr-0]
  match:
    image: isocorr:latest
    depends_on:
      isocorr-0: {condition: service_healthy}
      isocorr-1: {condition: service_healthy}
      isocorr-2: {condition: service_healthy}
    entrypoint: ["/bin/sh", "-c"]
    command:
      - >-
        isocorr generate creature /tmp/rest.off --level 4 &&
        isocorr generate creature /tmp/bent.off --level 4 --pose 1 &&
        isocorr --server isocorr-0:50051,isocorr-1:50051,isocorr-2:50051 match /tmp/rest.off /tmp/bent.off
        --samples 60 --seed 1 --pairs /tmp/rest_bent.pairs
    restart: "no"
volumes:
  data-0:
  data-1:
  data-2:
