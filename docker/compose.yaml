# One daemon with a named volume, and a one-shot client that matches two generated shapes on it.
#
#   docker compose -f docker/compose.yaml up --build
#
# tests/deploy/check_deploy.py runs the client's command against a local daemon.
name: isocorr
services:
  isocorrd:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: isocorr:latest
    command: ["--listen", "0.0.0.0:50051", "--data-dir", "/var/lib/isocorr", "--metrics-listen", "0.0.0.0:9100",
              "--workers", "2", "--grace-seconds", "30"]
    ports:
      - "50051:50051"
      - "9100:9100"
    volumes:
      - isocorr-data:/var/lib/isocorr
    stop_grace_period: 40s
    restart: unless-stopped
  match:
    image: isocorr:latest
    depends_on:
      isocorrd:
        condition: service_healthy
    entrypoint: ["/bin/sh", "-c"]
    command:
      - >-
        isocorr generate creature /tmp/rest.off --level 4 &&
        isocorr generate creature /tmp/bent.off --level 4 --pose 1 &&
        isocorr --server isocorrd:50051 match /tmp/rest.off /tmp/bent.off --samples 60 --seed 1 --pairs /tmp/rest_bent.pairs
    restart: "no"
volumes:
  isocorr-data:
