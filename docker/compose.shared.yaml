# The shared-queue mode: PostgreSQL and three daemons that are workers of one service, and a
# one-shot client that reaches them through one address (the service name `isocorr`, which
# resolves to every replica; any daemon answers for any job).
#
#   ISOCORR_DB_PASSWORD=$(openssl rand -hex 16) docker compose -f docker/compose.shared.yaml up --build
#
# Jobs, results, events and meshes are in the database's volume; the daemons keep nothing of their
# own. tests/deploy/check_deploy.py checks the commands and runs the client's against daemons on a
# real database. scripts/container_test.sh runs the same layout with podman, and kills a daemon.
name: isocorr-shared
services:
  postgres:
    image: postgres:15-bookworm
    environment:
      POSTGRES_USER: isocorr
      POSTGRES_DB: isocorr
      POSTGRES_PASSWORD: ${ISOCORR_DB_PASSWORD:?set ISOCORR_DB_PASSWORD}
    volumes: ["pgdata:/var/lib/postgresql/data"]
    healthcheck:
      test: ["CMD", "pg_isready", "-U", "isocorr", "-d", "isocorr", "-h", "127.0.0.1"]
      interval: 2s
      retries: 30
    restart: unless-stopped
  isocorr:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: isocorr:latest
    deploy:
      replicas: 3
    environment:
      # The URI in the environment, not on the command line; logged with the password blanked.
      ISOCORR_DATABASE: postgresql://isocorr:${ISOCORR_DB_PASSWORD:?set ISOCORR_DB_PASSWORD}@postgres:5432/isocorr
    command: ["--listen", "0.0.0.0:50051", "--data-dir", "/var/lib/isocorr", "--metrics-listen", "0.0.0.0:9100",
              "--workers", "2", "--grace-seconds", "30", "--lease-seconds", "15"]
    depends_on:
      postgres: {condition: service_healthy}
    stop_grace_period: 40s
    restart: unless-stopped
  match:
    image: isocorr:latest
    depends_on:
      isocorr: {condition: service_healthy}
    entrypoint: ["/bin/sh", "-c"]
    command:
      - >-
        isocorr generate creature /tmp/rest.off --level 4 &&
        isocorr generate creature /tmp/bent.off --level 4 --pose 1 &&
        isocorr --server isocorr:50051 match /tmp/rest.off /tmp/bent.off --samples 60 --seed 1 --pairs /tmp/rest_bent.pairs
    restart: "no"
volumes:
  pgdata:
