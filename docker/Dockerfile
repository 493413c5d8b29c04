# isocorr: the daemon (isocorrd) and the client (isocorr, with isocorr-remote beside it) in a slim
# Debian 12 image.
#
#   docker build -f docker/Dockerfile -t isocorr .          (from the repository root)
#   docker run -p 50051:50051 -p 9100:9100 -v isocorr-data:/var/lib/isocorr isocorr
#
# The build stage installs what it needs with the project's own scripts/setup.sh and builds with
# CMake exactly as the README and CI do; tests/deploy/check_deploy.py checks this file.

FROM debian:12 AS build
WORKDIR /src
COPY scripts/setup.sh scripts/setup.sh
RUN bash scripts/setup.sh && rm -rf /var/lib/apt/lists/*
COPY . .
RUN cmake -S . -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release -DISOCORR_BUILD_TESTS=OFF \
 && cmake --build /build --target isocorrd isocorr \
 && mkdir -p /out && cp /build/server/isocorrd /build/client/isocorr /build/client/isocorr-remote /out/

FROM debian:12-slim AS runtime
# Exactly the packages of the shared libraries `ldd` reports for isocorrd, isocorr and isocorr-remote.
RUN apt-get update \
 && apt-get install -y --no-install-recommends \
      libabsl20220623 libc-ares2 libc6 libcivetweb1 libcom-err2 libffi8 libfmt9 libgcc-s1 libgmp10 \
      libgnutls30 libgrpc++1.51 libgrpc29 libgssapi-krb5-2 libhogweed6 libidn2-0 libk5crypto3 \
      libkeyutils1 libkrb5-3 libkrb5support0 libldap-2.5-0 libnettle8 libopenmesh1 libp11-kit0 \
      libpng16-16 libpq5 libprometheus-cpp-core1.0 libprometheus-cpp-pull1.0 libprotobuf32 \
      libre2-9 libsasl2-2 libspdlog1.10 libsqlite3-0 libssl3 libstdc++6 libtasn1-6 libunistring2 zlib1g \
 && rm -rf /var/lib/apt/lists/*
RUN useradd --system --uid 10001 --user-group --home-dir /var/lib/isocorr --no-create-home isocorr \
 && mkdir -p /var/lib/isocorr && chown isocorr:isocorr /var/lib/isocorr
COPY --from=build /out/isocorrd /out/isocorr /out/isocorr-remote /usr/local/bin/
USER 10001:10001
VOLUME ["/var/lib/isocorr"]
# gRPC, then Prometheus metrics (/metrics).
EXPOSE 50051 9100
HEALTHCHECK --interval=10s --timeout=5s --start-period=30s --retries=3 \
  CMD ["isocorr", "--server", "127.0.0.1:50051", "health", "--timeout", "3"]
# SIGTERM drains: running jobs get --grace-seconds (give `docker stop` a longer -t).
STOPSIGNAL SIGTERM
ENTRYPOINT ["isocorrd"]
CMD ["--listen", "0.0.0.0:50051", "--data-dir", "/var/lib/isocorr", "--metrics-listen", "0.0.0.0:9100", \
     "--grace-seconds", "30"]
