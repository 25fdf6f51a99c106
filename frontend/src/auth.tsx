import { createContext, useCallback, useContext, useEffect, useState, type ReactNode } from "react";
import { api, must, setToken, setUnauthorizedHandler, getToken, type User } from "./api/client";

interface AuthState {
  user: User | null;
  ready: boolean;
  login(name: string, password: string): Promise<void>;
  logout(): void;
}

const AuthContext = createContext<AuthState>({
  user: null,
  ready: false,
  login: async () => {},
  logout: () => {},
});

export function AuthProvider({ children }: { children: ReactNode }) {
  const [user, setUser] = useState<User | null>(null);
  const [ready, setReady] = useState(false);

  const logout = useCallback(() => {
    setToken(null);
    setUser(null);
  }, []);

  useEffect(() => {
    setUnauthorizedHandler(logout);
    if (!getToken()) {
      setReady(true);
      return;
    }
    must(api.GET("/api/auth/me"))
      .then(setUser, () => setToken(null))
      .finally(() => setReady(true));
  }, [logout]);

  const login = useCallback(async (name: string, password: string) => {
    const out = await must(api.POST("/api/auth/login", { body: { name, password } }));
    setToken(out.access_token);
    setUser(out.user);
  }, []);

  return <AuthContext.Provider value={{ user, ready, login, logout }}>{children}</AuthContext.Provider>;
}

export function useAuth(): AuthState {
  return useContext(AuthContext);
}
